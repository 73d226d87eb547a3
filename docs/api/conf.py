"""Sphinx configuration of the API reference (``make docs``), built from the docstrings."""

import elastokin

project = "elastokin"
version = release = elastokin.__version__
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon"]
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the numpydoc sections say the types, with shapes and units
html_theme = "alabaster"
exclude_patterns = ["_build"]
