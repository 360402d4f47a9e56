# Parameters of the demonstration module "counter" (see hilare/counter/codels.py CounterConfig).
/counter:
  ros__parameters:
    period: 0.05              # count task period [s] (read-only)
    step: 1                   # increment per count step, non-zero, |step| <= 1000
    busy_time: 0.0            # CPU burnt per wake-up [s], to exercise overruns
    max_waits: 8              # most concurrent wait activities (read-only)
    control_poster_period: 1.0  # unsolicited control poster publication period [s]
