"""Looking at a pass-by in Exudyn: the SolutionViewer on ``passby.sol``, and a rendered frame without a display.

:func:`view_solution` rebuilds the pass-by model of a scenario and opens
Exudyn's SolutionViewer on its solution file (needs a display), with every
displacement drawn ``simulation.view_deflection_scale`` times its size and the
vehicle travelling along the rail (see
:class:`urva_exudyn.vehicle_graphics.PassByGraphics`); :func:`render_frame` draws
one frame of it to a PNG without a display (Exudyn's ray tracer).  They hand
the rebuilt model to Exudyn's viewer and renderer and build nothing
themselves; the VTK export for ParaView is :mod:`urva_exudyn.export`.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["replay_model", "render_frame", "view_solution"]


def replay_model(scenario, solution_path: str | Path, *, scale: float | None = None):
    """(model, solution) ready to view: the scenario's pass-by model and its solution file, coordinates x ``scale``.

    Rebuilds the pass-by model of ``scenario`` (assembled, not solved), loads
    the solution file and multiplies every coordinate in it by ``scale``
    (:func:`urva_exudyn.vehicle_graphics.prepare_replay`), so that Exudyn's
    graphics draw the deflections that many times their size.

    Parameters
    ----------
    scenario : urva_exudyn.scenario.Scenario
        The scenario that was run (the model must be the one that wrote the file).
    solution_path : str or pathlib.Path
        The binary solution file (``passby.sol``).
    scale : float, optional
        Drawing scale of the displacements, dimensionless; default the
        scenario's ``simulation.view_deflection_scale``.

    Returns
    -------
    (urva_exudyn.passby.PassByModel, dict)
        The rebuilt model (not solved) and the scaled solution
        (``exudyn.utilities.LoadSolutionFile`` layout; times in s,
        coordinates in m and rad, x ``scale``).

    Raises
    ------
    InputError
        When the file does not exist, or holds another number of coordinates
        than the scenario's model (it was written by another scenario or
        other ``--set`` overrides).
    """
    from exudyn.utilities import LoadSolutionFile
    from .errors import InputError
    from .passby import build_passby
    from .vehicle_graphics import prepare_replay

    path = Path(solution_path)
    if not path.is_file():
        raise InputError("no such solution file", field="solution file", value=str(path))
    model = build_passby(scenario)
    solution = LoadSolutionFile(str(path), verbose=False)
    n_coordinates = model.mbs.systemData.ODE2Size()
    if int(solution["columnsExported"][0]) != n_coordinates:
        raise InputError(f"holds {solution['columnsExported'][0]} coordinates, the scenario's model has "
                         f"{n_coordinates}: view it with the scenario (and --set overrides) it was run with",
                         field="solution file", value=str(path))
    factor = scenario.simulation.view_deflection_scale if scale is None else float(scale)
    return model, prepare_replay(model.mbs, model.handles, model.graphics, solution, factor)


def view_solution(scenario=None, solution_path: str | Path = "passby.sol", *, overrides=None,
                  scale: float | None = None) -> None:
    """Open Exudyn's SolutionViewer on a pass-by's solution file (needs a display; blocks until closed).

    Parameters
    ----------
    scenario : urva_exudyn.scenario.Scenario or str or pathlib.Path, optional
        The scenario run (a loaded :class:`~urva_exudyn.scenario.Scenario`, a
        TOML path, or None for the built-in default), with the same
        ``overrides`` as the run.
    solution_path : str or pathlib.Path
        ``passby.sol`` of the run.
    overrides : dict or list, optional
        The run's ``--set`` values (used only when ``scenario`` is a path or
        None).
    scale : float, optional
        Displacements drawn this many times their size, dimensionless
        (default ``simulation.view_deflection_scale``).

    Raises
    ------
    InputError
        When the scenario file or an override is invalid, or the solution file
        is missing or does not match the scenario (see :func:`replay_model`).
    """
    import exudyn as exu
    from .scenario import load_scenario
    if scenario is None or isinstance(scenario, (str, Path)):
        scenario = load_scenario(scenario, overrides or {})
    model, solution = replay_model(scenario, solution_path, scale=scale)
    ui = exu.special.userInterface
    ui.suppressRenderer = False
    ui.suppressSolutionViewer = False
    container = model.system_container
    container.visualizationSettings.general.autoFitScene = True
    container.visualizationSettings.nodes.show = False
    container.visualizationSettings.connectors.show = False
    container.visualizationSettings.markers.show = False
    container.visualizationSettings.loads.show = False
    model.mbs.SolutionViewer(solution)


def render_frame(model, solution: dict, image_path: str | Path, *, time_s: float | None = None,
                 size_px: tuple[int, int] = (1600, 900), width_m: float | None = None) -> np.ndarray:
    """Draw one frame of a replay to a PNG without a display (Exudyn's ray tracer).

    Parameters
    ----------
    model : urva_exudyn.passby.PassByModel
        The rebuilt model, from :func:`replay_model`.
    solution : dict
        The scaled solution, from :func:`replay_model`.
    image_path : str or pathlib.Path
        PNG written.
    time_s : float, optional
        The frame nearest this time (s); default the last frame.
    size_px : (int, int)
        Image width and height, pixels.
    width_m : float, optional
        Width of the view (m), centred on the vehicle at that frame; default
        the whole rail (1.05 x its length, centred on it).

    Returns
    -------
    numpy.ndarray
        The image, (height, width, 3) RGB 0-255.

    Raises
    ------
    RuntimeError
        When a body's graphics function failed while drawing (the first error
        is chained).
    """
    import exudyn as exu
    from exudyn.interactive import ShowImage
    from exudyn.utilities import SetSolutionState
    times = solution["data"][:, 0]
    row = len(times) - 1 if time_s is None else int(np.argmin(np.abs(times - time_s)))
    container = model.system_container
    settings = container.visualizationSettings
    settings.nodes.show = False
    settings.connectors.show = False
    settings.markers.show = False
    settings.loads.show = False
    # the window-less renderer draws the current state (it copies it into the visualization state)
    SetSolutionState(model.mbs, solution, row, exu.ConfigurationType.Current)
    model.mbs.systemData.SetTime(float(times[row]), exu.ConfigurationType.Current)
    rail_x = model.track_model.node_x_m
    graphics = model.graphics
    if width_m is None:
        width_m, centre_x = 1.05 * (rail_x[-1] - rail_x[0]), 0.5 * (rail_x[0] + rail_x[-1])
    else:
        centre_x = graphics.x_start_m + graphics.speed_m_s * float(times[row])
    # zoom: half the visible height (measured); the first window-less render takes its view from the
    # settings, later ones from the render state
    zoom, centre = 0.5 * width_m * size_px[1] / size_px[0], [centre_x, 0.6, 0.0]
    settings.general.autoFitScene = False
    settings.openGL.advanced.initialCenterPoint = centre
    settings.openGL.advanced.initialZoom = zoom
    container.renderer.SetModelView(zoom=zoom, centerPoint=centre)
    image = ShowImage(container, size=list(size_px), zoomAll=False, show=False, fileName=str(image_path))
    if model.graphics.errors:
        raise RuntimeError(f"drawing the pass-by failed: {model.graphics.errors[0]!r}") from model.graphics.errors[0]
    return image
