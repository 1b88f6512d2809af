# A request to lsred's recorder on /lsre/record_request: keep the last
# seconds and the next few (a driver's button, a fleet tool, a test).
# The same fields as daemon/idl/RecordRequest.idl.

builtin_interfaces/Time stamp
string reason                  # kept in the recording's meta.json
