"""What a scene is: a name, a description, a defaults dict and a builder.

Every parameter a scene leaves open is a key of ``defaults`` (the thesis's value), settable with
``nsmb run NAME --set key=value`` and recorded in the trajectory metadata. ``build(params)``
returns a :class:`SceneSetup` (model, initial state, optional controller and extra
:func:`nsmb.simulate.simulate` keywords); a scene with its own loop may give ``run`` instead.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from nsmb.model import Model, State
from nsmb.overrides import parse_assignments
from nsmb.runlimits import check_step

#: the ``nsmb run`` options a scene may take (``--h``, ``--t-final``, ``--solver``, ...)
CLI_OPTIONS = ("h", "t_final", "solver", "scheme", "progress", "record_every")
#: options only the generic engine path (a ``build`` scene) takes
BUILD_ONLY = ("scheme", "record_every")


def _flag(option: str) -> str:
    return "--" + option.replace("_", "-")


@dataclass
class SceneSetup:
    """The result of a scene's ``build``: what :func:`nsmb.simulate.simulate` needs."""

    model: Model
    state0: State
    controller: Any = None
    simulate_kwargs: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Scene:
    """A runnable problem.

    Parameters
    ----------
    name : str
        CLI name (``nsmb run NAME``), lowercase with dashes.
    description : str
        One line for ``nsmb problems``.
    defaults : mapping
        Every scene parameter with its default; the type of the default fixes how
        ``--set key=value`` is parsed (float, int, bool, str, tuple).
    build : callable
        ``build(params: dict) -> SceneSetup``.
    h, t_final : float
        Default step and duration (``--h``, ``--t-final``).
    run : callable, optional
        ``run(params, *, h, t_final, solver, progress) -> Trajectory`` for scenes that need
        more than one :func:`simulate` call; overrides ``build``.
    analytic : callable, optional
        ``analytic(params, t) -> {coordinate name: array}``: the closed-form answer of a
        validation scene at the run's times, drawn beside the simulated coordinates
        (``Trajectory.analytic``, :func:`nsmb.plots.plot_coordinates`).
    visual : callable, optional
        ``visual(traj) -> VisualScene``: the replay geometry of a ``run`` scene without an
        engine model (e.g. :mod:`nsmb.studies.disk_pile.visual`); engine scenes derive it
        from the model. Written as ``visual.json`` with the run.
    options : tuple of str, optional
        The ``nsmb run`` options the scene takes (names from :data:`CLI_OPTIONS`); giving
        another one is an error (:meth:`check_options`). Default: all of them for a
        ``build`` scene, all but ``scheme`` and ``record_every`` for a ``run`` scene.
    solver : str
        The per-step solver a run uses when none is given (``--solver``, ``run_scene``'s
        ``solver``): ``"prox"``, or e.g. ``"cholesky"`` for a closed chain whose steps are
        mostly equality systems (the fixed grasp).
    source : mapping, optional
        Where a scene file's scene came from: ``{"path": ..., "sha256": ...}``, set by
        :func:`nsmb.studies.load_scene_file` (a scene file leaves it unset) and written by
        :func:`run_scene` into the run's metadata as ``scene_file``, so a result names the
        file and the exact contents that produced it.
    """

    name: str
    description: str
    defaults: Mapping[str, Any]
    build: Callable[[dict[str, Any]], SceneSetup] | None = None
    h: float = 1e-4
    t_final: float = 1.0
    run: Callable[..., Any] | None = None
    analytic: Callable[[dict[str, Any], Any], dict[str, Any]] | None = None
    options: tuple[str, ...] | None = None
    visual: Callable[[Any], Any] | None = None
    solver: str = "prox"
    source: Mapping[str, str] | None = None

    def uses(self) -> tuple[str, ...]:
        """The ``nsmb run`` options this scene takes (see ``options``)."""
        if self.options is not None:
            return tuple(self.options)
        return tuple(o for o in CLI_OPTIONS if self.run is None or o not in BUILD_ONLY)

    def check_options(self, given: Iterable[str]) -> None:
        """Refuse options the scene would silently ignore.

        Raises
        ------
        ValueError
            Some of ``given`` (option names, e.g. ``"solver"``) are not in :meth:`uses`;
            the message names them and the ones the scene takes.
        """
        unused = [o for o in given if o not in self.uses()]
        if unused:
            takes = ", ".join(_flag(o) for o in self.uses()) or "none"
            own = ("; it stores every N-th state with --set record_every=N"
                   if "record_every" in unused and "record_every" in self.defaults else "")
            raise ValueError(f"problem {self.name!r} does not use "
                             f"{', '.join(_flag(o) for o in unused)} (it would be ignored); "
                             f"options it takes: {takes}{own}")

    def params(self, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Defaults updated with ``overrides``; unknown keys raise ``ValueError``."""
        p = dict(self.defaults)
        for k, v in (overrides or {}).items():
            if k not in p:
                raise ValueError(f"unknown parameter {k!r} for problem {self.name!r}; "
                                 f"valid keys: {', '.join(sorted(p))}")
            p[k] = v
        return p


def parse_overrides(scene: Scene, items: list[str] | None) -> dict[str, Any]:
    """Parse ``["key=value", ...]`` against ``scene.defaults`` (typed by the defaults, see
    :mod:`nsmb.overrides`); returns only the given keys."""
    return parse_assignments(items, scene.defaults, where=f" for problem {scene.name!r}")


def run_scene(scene: Scene | str, overrides: Mapping[str, Any] | None = None, *,
              h: float | None = None, t_final: float | None = None, solver: str | None = None,
              progress: bool = False, **simulate_kwargs: Any):
    """Build and simulate a scene; the trajectory's metadata records problem and parameters
    (and, for a scene file, ``scene_file``: its path and sha256).

    ``scene`` is a :class:`Scene`, a registered name or a scene file's path
    (:func:`nsmb.studies.resolve_scene`).

    ``h``, ``t_final`` and ``solver`` default to the scene's (:attr:`Scene.solver`).
    A step ``h`` longer than a positive ``t_final`` is refused (``ValueError``).
    ``simulate_kwargs`` (e.g. ``scheme``, ``record_every``) go to
    :func:`nsmb.simulate.simulate` and so need a ``build`` scene: a ``run`` scene refuses
    them (``ValueError`` naming them) instead of ignoring them.
    """
    from nsmb.simulate import simulate

    if isinstance(scene, str):  # a registered name or a scene file's path
        from nsmb.studies import resolve_scene

        scene = resolve_scene(scene)
    params = scene.params(overrides)
    h = scene.h if h is None else h
    t_final = scene.t_final if t_final is None else t_final
    solver = scene.solver if solver is None else solver
    check_step(float(h), float(t_final))
    if scene.run is not None:
        if simulate_kwargs:
            raise ValueError(f"problem {scene.name!r} runs its own loop and does not take "
                             f"{', '.join(sorted(simulate_kwargs))}")
        traj = scene.run(params, h=h, t_final=t_final, solver=solver, progress=progress)
    else:
        setup = scene.build(params)
        kw = dict(setup.simulate_kwargs)
        kw.update(simulate_kwargs)
        traj = simulate(setup.model, setup.state0, h=h, t_final=t_final,
                        controller=setup.controller, solver=solver, progress=progress, **kw)
    if scene.analytic is not None:
        traj.analytic = scene.analytic(params, traj.t)
    if scene.visual is not None:
        traj.visual = scene.visual
    traj.metadata["problem"] = scene.name
    if scene.source is not None:
        traj.metadata["scene_file"] = dict(scene.source)
    traj.metadata["parameters"] = {k: (list(v) if isinstance(v, tuple) else v)
                                   for k, v in params.items()}
    return traj
