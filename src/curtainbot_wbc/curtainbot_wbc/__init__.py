"""CurtainBot whole-body controller: the strictly prioritized QP over floating-base dynamics.

The pure-Python core and the `wbc` node are built in the WBC issue (#4); the package
exists now so that the workspace layout, dependencies and builds are settled.
"""
