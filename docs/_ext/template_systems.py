"""Documents each scalar-templated system once, under the name users import.

``TemplateSystem.define("Plant_")`` binds ``Plant_`` (the template) and the
instantiations ``Plant_[float]`` etc. under mangled names such as
``Plant_𝓣float𝓤`` in the module; ``Plant = Plant_[None]`` is the default (float)
instantiation. Autodoc would list the mangled names and show ``Plant`` as an
alias. This names the default instantiation after its public alias (in the docs
build only), skips the mangled names, and says on the page that ``Plant_[T]``
gives the other scalar types.
"""

import importlib
import pkgutil

from pydrake.systems.scalar_conversion import TemplateSystem

MANGLED = "\U0001d4e3"  # the 𝓣 of an instantiation's name


def _name_default_instantiations(app):
    import quad_drake

    named = set()  # a package re-exports its modules' systems: each is named once
    for info in pkgutil.walk_packages(quad_drake.__path__, "quad_drake."):
        module = importlib.import_module(info.name)
        for name, value in list(vars(module).items()):
            if not isinstance(value, TemplateSystem):
                continue
            default = value[None]
            if id(default) in named:
                continue
            for alias, bound in vars(module).items():
                if bound is default and MANGLED not in alias and id(default) not in named:
                    named.add(id(default))
                    default.__name__ = default.__qualname__ = alias
                    note = f"``{alias}`` is ``{name}[float]``"
                    if note in (default.__doc__ or ""):  # a rebuild in the same process
                        continue
                    default.__doc__ = (default.__doc__ or "").rstrip() + (
                        f"\n\n        {note}; ``{name}[T]`` for "
                        "T in (float, AutoDiffXd, Expression) gives the\n        other "
                        "scalar types (Drake's scalar conversion).\n"
                    )


def _skip(app, what, name, obj, skip, options):
    if MANGLED in name or isinstance(obj, TemplateSystem):
        return True
    return None


def setup(app):
    app.connect("builder-inited", _name_default_instantiations)
    app.connect("autodoc-skip-member", _skip)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
