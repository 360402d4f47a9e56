# Timing of one execution task (its codel steps run once per period).
string name
float64 period                    # nominal period [s]
float64 last_duration             # duration of the last step of every codel of the task [s]
float64 max_duration              # [s]
float64 mean_duration             # [s]
uint64 steps                      # task wake-ups so far
uint64 overruns                   # wake-ups whose step took longer than the period
uint64 missed_periods             # periods skipped between two wake-ups (late timer)
uint32 activity_count             # activities currently attached to the task
