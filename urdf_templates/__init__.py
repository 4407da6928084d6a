"""The parametric URDF template ``spm.urdf.xacro``, installed as package data of ``spm_pin.urdf_templates``.

This folder is mapped to the package by ``package-dir`` in pyproject.toml; the ``__init__.py`` makes it a
regular package, which the editable install needs to find it
(``importlib.resources.files("spm_pin.urdf_templates")``).
"""
