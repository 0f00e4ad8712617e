# One running node's claim on its fully qualified name, latched on `~/instance`. When two
# nodes of one name find each other, the one started later exits: the name check before
# spinning can miss a running node that a loaded machine discovers late.

# Wall clock when this instance was created (compared across processes of one machine).
builtin_interfaces/Time started
# Random; orders two instances created at the same instant, and tells a node its own claim.
uint8[16] instance_id
