"""Sphinx configuration: the API reference from the numpydoc docstrings, the Markdown references
in this folder, and a gallery of executed examples (``examples/``). Built by ``make docs`` with
warnings as errors."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

project = "vesicle-verifier"
author = "vesicle-verifier developers"
copyright = "2026, vesicle-verifier developers"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "auto_examples/*.ipynb", "auto_examples/*.py",
                    "auto_examples/*.zip", "auto_examples/*.json", "auto_examples/*.md5"]
root_doc = "index"

autosummary_generate = True
autodoc_default_options = {"members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "abort_on_example_error": True,
}

html_theme = "alabaster"
html_static_path = []


# --- The API reference pages, written from each package's curated ``__all__`` -----------------
# bim and reduced: the names their ``__all__`` exports; validation: every public module of its
# subpackages with an ``__all__`` (private modules, those starting with "_", are left out).

def _write_reference():
    import importlib
    import pkgutil
    import shutil
    from pathlib import Path

    out = Path(__file__).parent / "reference"
    shutil.rmtree(out, ignore_errors=True)  # pages of names no longer exported go too
    out.mkdir()
    titles = {"bim": "bim: the full boundary-integral solver",
              "reduced": "reduced: the paper's reduced model",
              "validation": "validation: the bridge, the studies, the sweep engine"}

    import inspect

    def section(modname, names, level="-"):
        # functions and classes get a page each; constants are listed with their values (an
        # autodoc page of an array would show numpy's own docstring)
        mod = importlib.import_module(modname)
        documented = [n for n in names if inspect.isroutine(getattr(mod, n))
                      or inspect.isclass(getattr(mod, n))]
        constants = [n for n in names if n not in documented
                     and not inspect.ismodule(getattr(mod, n))]
        head = f"``{modname}``"
        lines = [head, level * len(head), "", f".. automodule:: {modname}", "   :no-members:", "",
                 f".. currentmodule:: {modname}", ""]
        if documented:
            lines += [".. autosummary::", "   :toctree: generated", ""]
            lines += [f"   {n}" for n in documented] + [""]
        if constants:
            lines += ["Constants:", ""]
            for n in constants:
                value = " ".join(repr(getattr(mod, n)).split())
                lines += [f"- ``{n}`` = ``{value}``"]
            lines += [""]
        return lines

    for pkg in ("bim", "reduced"):
        mod = importlib.import_module(pkg)
        lines = [titles[pkg], "=" * len(titles[pkg]), ""]
        lines += section(pkg, sorted(mod.__all__))[3:]
        (out / f"{pkg}.rst").write_text("\n".join(lines))

    pkg = importlib.import_module("validation")
    lines = [titles["validation"], "=" * len(titles["validation"]), "",
             ".. automodule:: validation", "   :no-members:", ""]
    for info in sorted(pkgutil.walk_packages(pkg.__path__, "validation."), key=lambda i: i.name):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        mod = importlib.import_module(info.name)
        names = getattr(mod, "__all__", None)
        if names:
            lines += section(info.name, sorted(names))
    (out / "validation.rst").write_text("\n".join(lines))


_write_reference()
