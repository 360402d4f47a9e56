# GenoM activity life cycle: ETHER -> INIT -> START -> EXEC (repeated) -> END -> ETHER,
# plus INTER (being interrupted), FAIL (last clean-up before freezing), SLEEP (parked until an
# event) and ZOMBIE (abnormal stop: the module is frozen until an abort).
uint8 ETHER = 0
uint8 INIT = 1
uint8 START = 2
uint8 EXEC = 3
uint8 END = 4
uint8 INTER = 5
uint8 FAIL = 6
uint8 SLEEP = 7
uint8 ZOMBIE = 8

uint8 state
