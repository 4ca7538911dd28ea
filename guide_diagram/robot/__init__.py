"""The quadruped: model (``model``), depth camera (``camera``), handle and grip
(``grip``, ``handle_force``), base state (``base_state``), the ideal base and its
kinematic scene (``ideal_base``, ``ideal_scene``), the walking plant (``walking``) and the
trot locomotion controller behind velocity commands (``locomotion/``).
"""
