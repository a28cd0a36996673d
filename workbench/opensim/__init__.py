"""The OpenSim bridge, beside the build stage: OpenSim 4 models into the workbench's tables and
specs (``ostrich-import osim``, ``mot``, ``architecture``, ``contact``), built models out as
``.osim`` (``ostrich-export osim``), MuJoCo's and OpenSim's wrapping rules, and validation of
lengths and moment arms against OpenSim itself. The ``opensim`` package (PyPI) is imported
lazily, only where OpenSim is called; reading ``.osim`` and ``.mot`` files lives one level down
in ``workbench.osim_files``, since the build stage and mocap read them too."""
