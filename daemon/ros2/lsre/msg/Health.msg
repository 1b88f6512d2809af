# lsred's health, once a second on /lsre/health.
# The same fields, in the same order, as daemon/idl/Health.idl.

builtin_interfaces/Time stamp
uint64 ticks
uint64 deadline_misses
uint64 overruns                # ticks over their compute budget
uint64 rollouts_cut_short
float32 latency_median_ms      # tick compute time since start
float32 latency_p99_ms
float32 latency_max_ms
float32[4] camera_age_ms       # newest frame's age per view (model view order); -1: none yet
uint32[4] camera_faults        # CameraFault bits per view
float32 ego_age_ms             # oldest ego quantity's age; -1: never received
uint32 fault_flags             # of the last report
uint64 can_frames
uint64 can_error_frames
uint64 can_bus_off_events
uint64 can_dropped_frames
uint64 can_reconnects
bool watchdog_tripped          # the tick has stalled (now)
uint64 recordings_written      # by the recorder, since start
uint64 recordings_dropped      # not written: the recorder fell behind, the disk was full, ...
string model_id                # model name and SHA-256
string engine                  # "cpu" or "cuda"
