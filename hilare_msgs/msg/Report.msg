# The report (GenoM "bilan") of a request or an activity.
# code: 32-bit code, high 16 bits the module number (0 for the reports every module shares),
#       low 16 bits the report number within the module. 0 is OK.
# name: the report's symbolic name, e.g. "INVALID_PARAMETER" or "LOCAL_MINIMUM".
# message: what happened, for a person (which argument was wrong and why, who interrupted, ...).
uint32 OK = 0

uint32 code
string name
string message
