# One risk report per tick of lsred (every 100 ms) on /lsre/semantic_risk.
# The same fields, in the same order, as daemon/idl/SemanticRisk.idl.

# state: what the vehicle should act on now. CAUTION: safe now, but the early
# warning is on or the margin is inside its band.
uint8 STATE_SAFE=0
uint8 STATE_CAUTION=1
uint8 STATE_UNSAFE=2
uint8 STATE_FAULT=3

builtin_interfaces/Time stamp  # when the tick's inputs were taken (CLOCK_REALTIME)
uint64 tick                    # the tick number since start
float32 margin                 # g_t: classifier margin, negative = unsafe
float32 value                  # V_t: discounted margin over the rollout
float32 risk                   # in [0, 1]
uint8 state                    # STATE_*: the risk state, unsafe now
bool early_warning             # unsafe within the rollout's horizon; true on FAULT
uint32 fault_flags             # why FAULT: the bits of lsre_output.dbc's FaultFlags
uint16 rollout_steps           # how far the rollout looked
bool rollout_cut_short         # the tick ran out of budget
uint8 counterfactual_count     # how many of counterfactual_values hold a plan's value
float32[8] counterfactual_values  # V for each alternative plan
uint32 latency_us              # tick start to report
uint64 deadline_misses         # since start
