"""Plugins registered through Python entry points, checked against a contract (ROS-free).

A package adds a controller or an observer by naming a class in an entry-point group of its
``setup.py`` (``absmc_controller.controllers``, ``ndo_observer.observers``)::

    entry_points={'absmc_controller.controllers': ['my_smc = my_pkg.my_smc:MySmc']}

The registry reads the group once, loads every plugin and checks it against the group's
contract (required callables and attributes, the parameter specs). A plugin that fails is
refused with one line naming it and left out; the others stay usable. The built-in plugins
of the package that owns a group register the same way and come first, ordered by their
``PLUGIN_ORDER`` class attribute (setuptools writes entry points sorted by name); other
packages' plugins follow, sorted by name.

:meth:`PluginRegistry.register` adds a plugin at run time (tests, notebooks), checked the
same way, but raising the refusal instead of leaving the plugin out.
"""

from importlib import metadata
import re
import sys

from absmc_common.parameters import Param, ParameterError, validate

_NAME = re.compile(r'^[a-z][a-z0-9_]*$')
_DOTTED = re.compile(r'^[a-z][a-z0-9_]*(\.[a-z][a-z0-9_]*)*$', re.IGNORECASE)


def _describe(plugin):
    return f'{getattr(plugin, "__module__", "?")}:{getattr(plugin, "__qualname__", plugin)}'


class PluginRegistry:
    """The plugins of one entry-point group, by name.

    Parameters
    ----------
    group : str
        Entry-point group, for example ``'absmc_controller.controllers'``.
    kind : str
        What a plugin is, for messages (``'controller'``).
    callables : tuple of str
        Attributes every plugin must have and be able to call (``'from_parameters'``,
        ``'step'``, ...).
    error : type
        Exception class raised by :meth:`register` and :meth:`get` (the package's own).
    owner : str
        Distribution whose plugins are the built-ins (they come first).
    checks : callable, optional
        ``checks(plugin) -> str or None``: further contract checks; a string is the reason
        for refusing.
    """

    def __init__(self, group, kind, callables, error, owner, checks=None):
        self.group = group
        self.kind = kind
        self.callables = tuple(callables)
        self.error = error
        self.owner = owner
        self.checks = checks
        self._plugins = None
        self.refused = {}

    def _load(self):
        if self._plugins is not None:
            return
        self._plugins = {}
        loaded = []
        # A name seen twice (a package on sys.path twice) counts once.
        for entry in metadata.entry_points(group=self.group):
            if entry.name in self.refused or any(entry.name == e.name for e, _ in loaded):
                continue
            where = f'{self.kind} plugin {entry.name!r} ({entry.value})'
            try:
                plugin = entry.load()
            except Exception as error:  # a third-party import failure must not stop us
                reason = f'{where}: cannot be loaded: {type(error).__name__}: {error}'
                self._refuse(entry.name, reason)
                continue
            reason = self.problem(entry.name, plugin)
            if reason is not None:
                self._refuse(entry.name, f'{where}: {reason}')
                continue
            loaded.append((entry, plugin))

        def order(item):
            entry, plugin = item
            own = entry.dist is not None and entry.dist.name == self.owner
            return (not own, getattr(plugin, 'PLUGIN_ORDER', 0) if own else 0, entry.name)

        self._plugins = {entry.name: plugin for entry, plugin in sorted(loaded, key=order)}

    def _refuse(self, name, message):
        self.refused[name] = message
        print(f'{message}; {self.kind} {name!r} is not available', file=sys.stderr)

    def problem(self, name, plugin):
        """Why a plugin breaks the contract (one line), or None when it keeps it."""
        if not _NAME.match(name):
            return 'its name must be lower case letters, digits and _ (starting with a letter)'
        for attribute in self.callables:
            if not callable(getattr(plugin, attribute, None)):
                return f'missing method {attribute}()'
        specs = getattr(plugin, 'PARAMETERS', None)
        if not isinstance(specs, (list, tuple)):
            return 'PARAMETERS must be a list or tuple of absmc_common.parameters.Param'
        seen = set()
        for spec in specs:
            if not isinstance(spec, Param):
                return f'bad parameter spec {spec!r}: expected an absmc_common Param'
            if not _DOTTED.match(spec.name):
                return f'bad parameter spec {spec.name!r}: expected a dotted name'
            if spec.name in seen:
                return f'bad parameter spec {spec.name!r}: declared twice'
            if not spec.description:
                return f'bad parameter spec {spec.name!r}: no description'
            seen.add(spec.name)
        try:
            validate(specs, {})
        except ParameterError as error:
            return f'bad parameter spec: default {error}'
        if self.checks is not None:
            return self.checks(plugin)
        return None

    def register(self, name, plugin):
        """Add a plugin at run time (tests, notebooks); refuse it as at load, by raising."""
        self._load()
        if name in self._plugins:
            raise self.error(f'{self.kind} plugin {name!r}: the name is already registered '
                             f'({_describe(self._plugins[name])})')
        reason = self.problem(name, plugin)
        if reason is not None:
            raise self.error(f'{self.kind} plugin {name!r} ({_describe(plugin)}): {reason}')
        self._plugins[name] = plugin

    def unregister(self, name):
        """Remove a plugin added by :meth:`register` (or any other)."""
        self._load()
        self._plugins.pop(name, None)

    def names(self):
        """Registered names, built-ins first."""
        self._load()
        return tuple(self._plugins)

    def get(self, name):
        """The plugin of a name; an unknown or refused name raises, listing the valid ones."""
        self._load()
        if name in self._plugins:
            return self._plugins[name]
        if name in self.refused:
            raise self.error(self.refused[name])
        raise self.error(f'unknown {self.kind} {name!r}; expected one of: '
                         + ', '.join(self._plugins))

    def parameters(self, prefix_of):
        """Every plugin's Param specs under its prefix, ``prefix_of(name, plugin)``."""
        self._load()
        specs = []
        for name, plugin in self._plugins.items():
            prefix = prefix_of(name, plugin)
            for spec in plugin.PARAMETERS:
                full = f'{prefix}.{spec.name}' if prefix else spec.name
                specs.append(Param(full, spec.default, spec.description, spec.unit, spec.low,
                                   spec.high, spec.choices, spec.kind, spec.dynamic))
        return specs
