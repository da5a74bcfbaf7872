"""gac: Bellman score estimation."""

from gac.settings.resolvers import register as _register_resolvers

_register_resolvers()
