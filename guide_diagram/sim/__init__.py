"""Building and running the diagram.

- ``scenario``: the typed Scenario that composes every block's Params, and its loader;
- ``diagram``: ``build_guide_diagram``, the one builder of the closed loop;
- ``run``: ``run``/``simulate``, the run monitor (fall, completion) and log collection;
- ``outputs``: atomic writing of log.npz, summary.json and figures;
- ``visualization``: Meshcat (bound to localhost) and the scene;
- ``bench``: real-time factors measured in one run.
"""
