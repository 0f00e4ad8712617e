# One latched fault of the hydraulics driver. The driver latches at most one fault per
# (kind, source); a repeated cause updates nothing. Consumers act on kind and source,
# never on detail.

uint8 KIND_BOOT_TIMEOUT=1        # no controller heartbeat within boot_timeout (source: channel)
uint8 KIND_HEARTBEAT_LOST=2      # controller heartbeat older than heartbeat_timeout (source: channel)
uint8 KIND_HEARTBEAT_STALE=3     # controller heartbeat counter stuck (source: channel)
uint8 KIND_FEEDBACK_MISSING=4    # a cylinder's feedback older than feedback_timeout (source: cylinder)
uint8 KIND_FEEDBACK_STALE=5      # a cylinder's feedback counter stuck (source: cylinder)
uint8 KIND_CHECKSUM=6            # checksum errors beyond max_checksum_errors (source: channel)
uint8 KIND_EMCY=7                # an EMCY frame from the controller (source: cylinder or channel)
uint8 KIND_AXIS_FAULT=8          # an axis reports the CiA 408 FAULT state (source: channel)
uint8 KIND_ENABLE_TIMEOUT=9      # axes did not reach HOLD within enable_timeout (source: driver)
uint8 KIND_BUS_ERROR=10          # send failure, bus-off or a dead receive thread (source: channel)
uint8 KIND_ESTOP=11              # an e-stop request (source: who asked, e.g. "service", "console")
uint8 KIND_VACUUM_LOST=12        # vacuum below the hold threshold with the suction on (source: gripper)
uint8 KIND_GRIPPER_FEEDBACK=13   # gripper feedback missing or stale (source: gripper)

# One of the KIND_* constants above.
uint8 kind
# Where the fault comes from: a channel, cylinder or device name (see each kind above).
string source
# Human-readable detail at the time it latched (values, thresholds); for people, not for parsing.
string detail
# When it latched, on the driver's clock.
builtin_interfaces/Time stamp
