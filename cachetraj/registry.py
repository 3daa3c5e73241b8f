"""Named functions of one kind (methods, exact engines, caching methods), loaded on first use.

A :class:`Registry` maps a name to a target, ``"module:function"`` (imported on first use, so
that ``cachetraj --help`` does not load SCIP or numba) or the function itself. Every lookup
and every option check raises the same :class:`~cachetraj.errors.InputError`: it names the
kind, the unknown value, the closest known one and the choices. The CLI, the sweep parser
and the Python API all validate through the registries, so a misspelt method, engine or
option gives the same message from every entry point.

Options are declared: a registered function takes its options as keyword-only parameters.
:meth:`Registry.check_options` refuses any other keyword (nothing is silently ignored). A
function that takes ``**options`` forwards them to another registry's function (``exact`` to
its engine) and leaves the check to that registry.

Adding a method is writing it and one line in its registry::

    METHODS.register("my-method", "mypackage.module:my_method")

An entry may carry facets, more targets under names of their own: an exact engine's
``caching`` facet is its adapter of the joint caching model. :meth:`Registry.facet_view` is
the registry of one facet (the caching layer's engines), kept in step with its source, so
that one registration declares everything an engine takes.
"""

from __future__ import annotations

import functools
import importlib
import inspect
from collections.abc import Callable, Iterable, Iterator, Mapping
from types import MappingProxyType
from typing import Any

from cachetraj.errors import InputError, check_choice, hint

#: A registry target: ``"module:function"`` or the function.
Target = str | Callable[..., Any]


class Registry:
    """Names of one ``kind`` -> their functions, imported lazily.

    ``name in registry``, ``iter(registry)`` (the names), ``registry[name]`` (the target)
    and ``registry[name] = target`` work as for a dict; :meth:`get` loads the function.

    Parameters
    ----------
    kind
        What the names are, for messages (``"method"``, ``"exact engine"``, ...).
    targets
        Initial name -> target entries, in the order they are listed to users.
    """

    def __init__(self, kind: str, targets: Mapping[str, Target] | None = None):
        self.kind = kind
        self._targets: dict[str, Target] = {}
        self._facets: dict[str, dict[str, Target]] = {}
        for name, target in (targets or {}).items():
            self.register(name, target)

    # -- the mapping: name -> target -------------------------------------------------------
    def __contains__(self, name: object) -> bool:
        return name in self._targets

    def __getitem__(self, name: str) -> Target:
        return self._targets[name]

    def __setitem__(self, name: str, target: Target) -> None:
        self.register(name, target)

    def __delitem__(self, name: str) -> None:
        del self._targets[name]
        del self._facets[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._targets)

    def __len__(self) -> int:
        return len(self._targets)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, {self._targets!r})"

    def register(self, name: str, target: Target, **facets: Target) -> None:
        """Add (or replace) ``name``; ``target`` and each facet (e.g. an engine's
        ``caching=`` adapter) are ``"module:function"`` or the function."""
        for value in (target, *facets.values()):
            if isinstance(value, str) and value.count(":") != 1:
                raise ValueError(f"a registry target reads 'module:function', got {value!r}")
        self._targets[name] = target
        self._facets[name] = dict(facets)

    def facet_view(self, facet: str, kind: str | None = None) -> Registry:
        """The registry of the entries with ``facet``, the facet as their target; it follows
        this one (a name registered here later is in it), and is registered through it."""
        return _FacetView(self, facet, kind or self.kind)

    @property
    def names(self) -> tuple[str, ...]:
        """The registered names, in registration order."""
        return tuple(self._targets)

    # -- validation and loading ------------------------------------------------------------
    def check(self, name: Any, *, field: str | None = None, source: str | None = None) -> str:
        """``name`` if registered, else :class:`InputError` naming the choices and a hint."""
        check_choice(name, self.names, what=self.kind, field=field, source=source)
        return name

    def get(
        self, name: Any, *, field: str | None = None, source: str | None = None
    ) -> Callable[..., Any]:
        """The function registered as ``name`` (imported now if named by a string)."""
        target = self._targets[self.check(name, field=field, source=source)]
        if callable(target):
            return target
        module, function = target.split(":")
        return getattr(importlib.import_module(module), function)

    def options(self, name: str) -> tuple[str, ...] | None:
        """The keyword options ``name`` declares; ``None`` if it forwards ``**options``."""
        return _declared(self.get(name))

    def defaults(self, name: str) -> Mapping[str, Any]:
        """Default of each keyword-only parameter of ``name``'s function
        (``inspect.Parameter.empty`` for one without)."""
        return _defaults(self.get(name))

    def check_options(
        self,
        name: str,
        options: Iterable[str],
        *,
        also: Iterable[str] = (),
        field: str | None = None,
        source: str | None = None,
    ) -> None:
        """Refuse an option ``name`` does not declare (:class:`InputError` with a hint).

        ``also``: options the caller forwarding to ``name`` takes itself (``exact``'s
        ``engine``), listed and hinted with the function's own.
        """
        declared = self.options(name)
        if declared is None:
            return
        accepted = (*also, *declared)
        for option in options:
            if option not in accepted:
                raise InputError(
                    f"{self.kind} {name!r} takes no option {option!r}; "
                    f"{hint(str(option), accepted)}its options: {', '.join(accepted) or 'none'}",
                    source=source,
                    field=field,
                )

    def call(self, name: str, *args: Any, **options: Any) -> Any:
        """Check ``name`` and the options, then call ``name``'s function."""
        function = self.get(name)
        self.check_options(name, options)
        return function(*args, **options)


class _FacetView(Registry):
    """:meth:`Registry.facet_view`: one facet of another registry's entries, read live."""

    def __init__(self, source: Registry, facet: str, kind: str):
        self.kind = kind
        self._source, self._facet = source, facet

    @property
    def _targets(self) -> dict[str, Target]:  # type: ignore[override]
        facets = self._source._facets
        return {name: facets[name][self._facet] for name in facets if self._facet in facets[name]}

    def register(self, name: str, target: Target, **facets: Target) -> None:
        raise TypeError(f"register {name!r} in the registry this view of {self._facet!r} reads")

    def __delitem__(self, name: str) -> None:
        raise TypeError(f"remove {name!r} from the registry this view of {self._facet!r} reads")


@functools.cache
def _defaults(function: Callable[..., Any]) -> Mapping[str, Any]:
    parameters = inspect.signature(function).parameters.values()
    keyword = {p.name: p.default for p in parameters if p.kind is inspect.Parameter.KEYWORD_ONLY}
    return MappingProxyType(keyword)  # cached: read-only


@functools.cache
def _declared(function: Callable[..., Any]) -> tuple[str, ...] | None:
    """Keyword-only parameters of ``function`` (``None`` if it takes ``**options``), worked
    out once per function (``inspect.signature`` on every call cost a few per cent of a
    greedy solve at 50 locations)."""
    parameters = inspect.signature(function).parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters):
        return None
    return tuple(p.name for p in parameters if p.kind is inspect.Parameter.KEYWORD_ONLY)
