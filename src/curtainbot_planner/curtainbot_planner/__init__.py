"""CurtainBot planner: gaits, trunk motion, fixed-point turning and installation tasks.

The pure-Python core and the `planner` node are built in the planner issue (#6); the
package exists now so that the workspace layout, dependencies and builds are settled.
"""
