"""Controllers by name: the built-in ones, and a user's own from a file or a module.

An :class:`Entry` is what a scenario file, a command's ``--controllers`` and
:func:`quadtrack.controllers.make` know of a controller: how to build it from gain overrides
and options, its gains dataclass (what ``[gains.NAME]`` sets and ``quadtrack tune``
searches), its options with their defaults (``[options.NAME]``), and the extra it needs.
The built-in entries are :data:`quadtrack.controllers.REGISTRY`; :func:`load` makes one for a
reference ``path/to/file.py:ATTRIBUTE`` or ``package.module:ATTRIBUTE``, where the attribute
is

- a control law ``law(t, state, reference, gains, memory)`` (``numba.njit`` or plain Python):
  flown as a :class:`~quadtrack.controllers.base.FunctionController` without gains;
- a controller class: one with ``bind`` (a compiled law's, as the built-in ones) or a
  vectorised Python controller (``sample_rate``, ``start``, ``__call__``:
  :mod:`quadtrack.controllers.vectorized`). A dataclass whose ``gains`` field defaults to a
  dataclass has tunable gains; its other fields with defaults are its options;
- a function of no arguments that returns such a controller.

Its name is the controller's ``name`` (the attribute's own name where it has none).
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import importlib.util
import inspect
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quadtrack.errors import ConfigurationError

REFERENCE_FORMS = "path/to/file.py:ATTRIBUTE or package.module:ATTRIBUTE"


@dataclass(frozen=True)
class Entry:
    """One controller that can be named (module docstring).

    ``build(gains, **options)`` makes the controller from an instance of ``gains`` (None for
    a controller without one); ``options`` maps each option to its default. ``python``:
    whether it is a vectorised Python controller, called once per sample for the whole batch
    (else a compiled law run inside the engine's loop). ``requires``: the extra it needs,
    ``reference``: where a user's controller was loaded from (None for a built-in).
    """

    name: str
    build: Callable[..., Any] = field(repr=False)
    gains: type[Any] | None = None
    options: Mapping[str, Any] = field(default_factory=dict)
    python: bool = False
    requires: str | None = None
    reference: str | None = None

    def make(self, gains: Mapping[str, Any] | None = None, **options: Any) -> Any:
        """The controller with ``gains`` overriding its default gains, and ``options``."""
        if self.gains is None:
            if gains:
                raise ConfigurationError(
                    f"controller {self.name!r} has no gains dataclass; it takes no gains"
                )
            return self.build(None, **options)
        known = {f.name for f in dataclasses.fields(self.gains)}
        unknown = sorted(set(gains or {}) - known)
        if unknown:
            raise ConfigurationError(
                f"unknown {self.name} gain {unknown[0]!r}; allowed: {', '.join(sorted(known))}"
            )
        return self.build(self.gains(**(gains or {})), **options)

    def __reduce__(self) -> Any:
        # A user's controller is found again from its reference where the entry is unpickled
        # (a worker process has not imported the user's file).
        if self.reference is not None:
            return load, (self.reference,)
        return super().__reduce__()


def law_entry(cls: type[Any], gains: type[Any]) -> Entry:
    """The entry of a controller dataclass with a ``gains`` field (the built-in laws)."""
    return class_entry(cls, getattr(cls, "name", cls.__name__), gains)


def class_entry(
    cls: type[Any], name: str, gains: type[Any] | None, *, python: bool = False,
    reference: str | None = None,
) -> Entry:  # fmt: skip
    """The entry of a controller class: a dataclass's fields with defaults (less ``gains``
    and ``name``) are its options; a plain class is built without arguments."""
    options: dict[str, Any] = {}
    if dataclasses.is_dataclass(cls):
        for f in dataclasses.fields(cls):
            if f.name in ("gains", "name") or not f.init:
                continue
            if f.default is not dataclasses.MISSING:
                options[f.name] = f.default
            elif f.default_factory is not dataclasses.MISSING:
                options[f.name] = f.default_factory()

    def build(gains: Any, **chosen: Any) -> Any:
        return cls(**chosen) if gains is None else cls(gains=gains, **chosen)

    return Entry(name, build, gains, options, python=python, reference=reference)


def load(reference: str, base: Path | None = None) -> Entry:
    """The entry of the controller ``reference`` names (module docstring).

    Parameters
    ----------
    reference : str
        ``path/to/file.py:ATTRIBUTE`` (relative to ``base``, default the working directory)
        or ``package.module:ATTRIBUTE``.
    base : Path, optional
        The folder a relative file path starts from (a scenario file's own).

    Raises
    ------
    ConfigurationError
        One line naming the reference: not of either form, a file or module not found, an
        import that raised, a missing attribute, or an attribute that is not a controller.
    """
    where, colon, attribute = reference.rpartition(":")
    if not colon or not where or not attribute.isidentifier():
        raise ConfigurationError(
            f"controller {reference!r}: not a built-in name, and not a reference of the form "
            f"{REFERENCE_FORMS}"
        )
    if where.endswith(".py"):
        path = Path(where).expanduser()
        path = (path if path.is_absolute() else (base or Path.cwd()) / path).resolve()
        module = _module_from_file(reference, path)
        reference = f"{path}:{attribute}"  # where a worker process finds it again
    else:
        module = _module(reference, where)
    if not hasattr(module, attribute):
        public = sorted(  # what the module itself defines that could be called
            n for n, v in vars(module).items()
            if not n.startswith("_") and callable(v)
            and getattr(v, "__module__", None) == module.__name__
        )  # fmt: skip
        raise ConfigurationError(
            f"controller {reference!r}: {where} has no attribute {attribute!r}; it defines: "
            f"{', '.join(public) or 'nothing to call'}"
        )
    return entry_of(getattr(module, attribute), attribute, reference)


def _module_from_file(reference: str, path: Path) -> Any:
    """The module of a user's file, imported once per file under a name of its own."""
    if not path.is_file():
        raise ConfigurationError(f"controller {reference!r}: no file {path}")
    name = "quadtrack_user_" + hashlib.sha256(str(path).encode()).hexdigest()[:16]
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ConfigurationError(f"controller {reference!r}: {path} cannot be imported")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # before running it: dataclasses look their module up
    try:
        spec.loader.exec_module(module)
    except Exception as error:  # the user's code, whatever it raises: one line, not a trace
        del sys.modules[name]
        raise ConfigurationError(
            f"controller {reference!r}: importing {path.name} raised "
            f"{type(error).__name__}: {error}"
        ) from None
    return module


def _module(reference: str, name: str) -> Any:
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as error:
        raise ConfigurationError(
            f"controller {reference!r}: no module {error.name!r} (a file needs its .py)"
        ) from None
    except Exception as error:  # the user's code, whatever it raises: one line, not a trace
        raise ConfigurationError(
            f"controller {reference!r}: importing {name} raised {type(error).__name__}: {error}"
        ) from None


def entry_of(target: object, attribute: str, reference: str) -> Entry:
    """The entry of what a reference found: a law, a controller class or a factory."""
    from quadtrack.controllers.base import FunctionController, is_compiled

    if is_compiled(target) or _is_law(target):
        name = getattr(target, "__name__", attribute)

        def build(gains: Any) -> Any:
            return FunctionController(target, name=name)  # type: ignore[arg-type]

        return Entry(name, build, reference=reference)
    if inspect.isclass(target):
        sample = _controller(reference, target, _construct(reference, target))
        gains = _gains_class(target)
        return class_entry(target, sample.name, gains, python=_python(sample),
                           reference=reference)  # fmt: skip
    if callable(target):
        sample = _controller(reference, target, _construct(reference, target))

        def factory(gains: Any) -> Any:
            return target()

        return Entry(sample.name, factory, python=_python(sample), reference=reference)
    raise ConfigurationError(
        f"controller {reference!r}: {attribute} ({type(target).__name__}) is not a control "
        "law, a controller class or a function returning a controller (docs/controllers.md)"
    )


def _is_law(target: object) -> bool:
    """Whether ``target`` is a plain function with the law's five parameters."""
    if not inspect.isfunction(target):
        return False
    parameters = inspect.signature(target).parameters.values()
    positional = [p for p in parameters if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    return len(positional) == 5


def _construct(reference: str, target: Callable[..., Any]) -> Any:
    try:
        return target()
    except Exception as error:  # the user's code, whatever it raises: one line, not a trace
        raise ConfigurationError(
            f"controller {reference!r}: calling it without arguments raised "
            f"{type(error).__name__}: {error} (a controller class needs defaults for every "
            "field)"
        ) from None


def _controller(reference: str, target: object, made: object) -> Any:
    """``made`` if it is a controller, with a name; else one line saying what one is."""
    from quadtrack.controllers.vectorized import is_vectorized

    if not (hasattr(made, "bind") or is_vectorized(made)):
        raise ConfigurationError(
            f"controller {reference!r}: {type(made).__name__} is not a controller; it needs "
            "bind(params, variant) (a compiled law's) or sample_rate, start(params, n_runs) and "
            "__call__(t, x, ref) (a Python controller): docs/controllers.md"
        )
    if not isinstance(getattr(made, "name", None), str):
        raise ConfigurationError(
            f"controller {reference!r}: {type(made).__name__} has no name; give it name: str"
        )
    return made


def _python(controller: object) -> bool:
    from quadtrack.controllers.vectorized import is_vectorized

    return is_vectorized(controller)


def _gains_class(cls: type[Any]) -> type[Any] | None:
    """The dataclass a controller dataclass's ``gains`` field defaults to, if any."""
    if not dataclasses.is_dataclass(cls):
        return None
    for f in dataclasses.fields(cls):
        if f.name == "gains" and f.default_factory is not dataclasses.MISSING:
            made = f.default_factory()
            return type(made) if dataclasses.is_dataclass(made) else None
    return None
