"""Sphinx configuration: the user guides (Markdown, through MyST) and the API reference
generated from the numpydoc docstrings. ``make docs`` builds it with warnings as errors."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

project = "granimpact"
author = "the granimpact developers"
from granimpact import __version__ as release  # noqa: E402

version = release
extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "examples/*.ipynb_checkpoints"]
autosummary_generate = True
autodoc_default_options = {"members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
myst_heading_anchors = 3
html_theme = "alabaster"
html_static_path = []
intersphinx_mapping = {}
suppress_warnings = ["myst.xref_missing"]
nitpicky = False

# --------------------------------------------------------------------------
# API pages: one per public surface, every name of its __all__, written at
# each build so the reference can never fall behind the code.
# --------------------------------------------------------------------------
import importlib  # noqa: E402
import inspect  # noqa: E402

API = {
    "tracking": ("tracking", "footage -> trajectory"),
    "simulate": ("simulate", "configuration -> run: the paper's molecular dynamics"),
    "compare": ("compare", "trajectories and runs -> fits, figures, reports"),
    "formats": ("granimpact.formats", "the shared formats: trajectory, run folder, JSON"),
    "constants": ("granimpact.constants", "the paper's numbers and the shared defaults"),
    "kinematics": ("granimpact.kinematics", "the free-fall fit, v and a; a lab's own table"),
    "validation": ("granimpact.validation", "the validators every configuration uses"),
    "errors": ("granimpact.errors", "bad input and notes"),
    "pipeline": ("granimpact.pipeline", "what chains the packages: report, demo"),
    "calibration": ("granimpact.calibration", "contact parameters fitted to a tracked drop; "
                    "predictions"),
    "options": ("granimpact.options", "the command line's one vocabulary of flags"),
}


def _directive(module, name):
    obj = getattr(module, name)
    if inspect.isclass(obj):
        return f".. autoclass:: {module.__name__}.{name}\n   :members:\n"
    if callable(obj):
        return f".. autofunction:: {module.__name__}.{name}\n"
    return f".. autodata:: {module.__name__}.{name}\n   :annotation:\n"


def _write_api_pages():
    folder = Path(__file__).parent / "api"
    folder.mkdir(exist_ok=True)
    pages = []
    for page, (modname, what) in API.items():
        module = importlib.import_module(modname)
        names = getattr(module, "__all__", None) or [
            n for n in vars(module) if not n.startswith("_") and n.isupper()]
        title = f"``{modname}``: {what}"
        body = [title, "=" * len(title), "", f".. automodule:: {modname}", ""]
        body += [_directive(module, n) for n in sorted(names)]
        (folder / f"{page}.rst").write_text("\n".join(body) + "\n")
        pages.append(page)
    index = ["API reference", "=============", "",
             "Every ``granimpact`` command is one of these functions, with the same keywords "
             "and defaults; the flags are listed in :mod:`granimpact.options`.", "",
             ".. toctree::", "   :maxdepth: 1", ""] + [f"   {p}" for p in pages]
    (folder / "index.rst").write_text("\n".join(index) + "\n")


_write_api_pages()
