"""Registers the ``swirl/NAME-v0`` environments when Gymnasium is imported.

Gymnasium 1.x loads no plugins, so ``gym.make("swirl/pp-po-v0")`` would need
``import swirl`` first. ``swirl_gym.pth`` (installed beside this file) runs
:func:`install` at interpreter start-up: it only puts a finder on
``sys.meta_path``, which imports nothing until ``gymnasium`` itself is
imported; then, once Gymnasium's own module has run, it imports
``swirl.envs``, which registers every domain. Set ``SWIRL_NO_GYM_HOOK=1`` to
turn it off.
"""
import os
import sys


class _Loader:
    def __init__(self, loader):
        self._loader = loader

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module):
        self._loader.exec_module(module)
        try:
            import swirl.envs  # noqa: F401  (registers on import)
        except Exception as e:  # never break `import gymnasium`
            import warnings

            warnings.warn(f"swirl: the environments were not registered with Gymnasium: {e}")

    def __getattr__(self, name):
        return getattr(self._loader, name)


class _Finder:
    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)
        from importlib.machinery import PathFinder

        spec = PathFinder.find_spec(name, path)
        if spec is not None and spec.loader is not None:
            spec.loader = _Loader(spec.loader)
        return spec


def install():
    if os.environ.get("SWIRL_NO_GYM_HOOK") or "gymnasium" in sys.modules:
        return
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder())
