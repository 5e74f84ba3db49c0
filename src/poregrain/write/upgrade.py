"""What older versions wrote, read in today's layout: the one module that knows old formats.

The model and the fluid field read only today's layout (:meth:`poregrain.model.Model.set_state`
and :meth:`poregrain.fluid.field.FluidField.set_state` refuse a state of another shape);
everything older is upgraded here, once, where the file is read.

* **Checkpoints** (:func:`poregrain.write.checkpoint.read_checkpoint` calls
  :func:`upgrade_model_state` on the payload's ``model``). The layouts upgraded, oldest
  first; each is what the code that wrote it would have continued with:

  - the fluid state without ``reference`` (the grain positions at the last solve) or
    ``held`` (the forces extrapolated between solves), written before the sub-steps, when
    the fluid was solved every step and neither is read: the state's own grain positions
    and no held forces; without ``auto_dt`` (the time step the automatic sub-steps were chosen
    for): not chosen yet;
  - release 0.2.0's fluid state: one ``work`` array whose first `OLD_WORK_CLOCK` entries
    were the clock, then `OLD_NODE_BLOCKS` node blocks, of which blocks 0, 1 (the cached
    ∇P/(1−Φ)) and 8 (the solid fraction) were state; a 10-slot ``wall`` (before the
    loading's slots) and 10 ``iparams`` (before ``IP_COUPLING``: the central force);
  - a ``wall`` shorter than `poregrain.state.N_WALL` (before the loading's slots, before
    the adjoint force's x-tractions): the missing slots are 0;
  - a fluid ``clock`` shorter than ``N_CLOCK`` (before the energy audit's slots, before
    the x-tractions): the missing slots are 0 (audit off, no traction);
  - fluid state ``blocks`` without the vapour block (before the cavitation floor): no
    vapour.

  A state already in today's layout is returned unchanged (the same arrays); a state that
  is not a :class:`~poregrain.model.Model`'s (another model handed to a
  :class:`~poregrain.simulation.Simulation`) is left alone.
* **Packing caches** are never upgraded: their file name holds a hash of
  ``poregrain.preparation.PREPARATION_VERSION``, so a file of another version is never
  found, and a file that cannot be read as today's layout is prepared again
  (:func:`poregrain.preparation.prepare_layer`).
* **Output files** of the earlier layout (``format = "poregrain-output-1"``: the time series
  in a ``/timeseries`` group, every snapshot field in its ``/snapshots/<k>`` group) are read
  through :func:`is_format_1` and :func:`series_group`, which the readers
  (:mod:`poregrain.write.readers`, :mod:`poregrain.write.xarray_view`) call: there the
  layout is a choice of HDF5 group, not a conversion of values.

Example:
    >>> import numpy as np
    >>> old = {"position": np.zeros((2, 2)), "wall": np.arange(10.0)}
    >>> upgrade_model_state(old)["wall"]
    array([0., 1., 2., 3., 4., 5., 6., 7., 8., 9., 0., 0., 0., 0., 0., 0.])
"""

from __future__ import annotations

from typing import Any

import numpy as np

from poregrain.fluid import layout as K
from poregrain.state import N_WALL
from poregrain.write.output_layout import _h5py, _series_names

__all__ = ["OLD_NODE_BLOCKS", "OLD_WORK_CLOCK", "upgrade_model_state"]

#: release 0.2.0's fluid ``work`` array: the clock in its first 8 entries ...
OLD_WORK_CLOCK = 8
#: ... then 9 node blocks (``ny·nx`` each), of which these were state: ∇P/(1−Φ) x, y and
#: the free grains' solid fraction
OLD_NODE_BLOCKS = 9
OLD_STATE_BLOCKS = (0, 1, 8)


def _padded(values: Any, size: int) -> np.ndarray:
    """``values`` followed by zeros up to ``size`` entries (unchanged if not shorter)."""
    array = np.asarray(values)
    if array.size >= size:
        return array
    return np.concatenate([array, np.zeros(size - array.size, array.dtype)])


def upgrade_fluid_state(state: dict[str, Any], position: np.ndarray) -> dict[str, Any]:
    """A `FluidField` state (the model state's ``fluid_*`` entries without the prefix) of an
    older layout in today's; ``position`` (N, 2) [m]: the grains' positions of the same
    state. See the module docstring for the layouts."""
    state = dict(state)
    n = np.asarray(state["pressure"]).size
    if "clock" not in state and "work" in state:  # release 0.2.0: the clock inside `work`
        old = np.asarray(state.pop("work"))
        state["clock"] = old[:OLD_WORK_CLOCK].copy()
        state["blocks"] = np.stack(
            [old[OLD_WORK_CLOCK + k * n : OLD_WORK_CLOCK + (k + 1) * n] for k in OLD_STATE_BLOCKS]
        )
    state["clock"] = _padded(state["clock"], K.N_CLOCK)
    state["iparams"] = _padded(state["iparams"], K.N_IPARAMS)  # 0 = COUPLING_CENTRAL
    blocks = np.asarray(state["blocks"])
    if blocks.ndim == 2 and blocks.shape[0] < len(K.STATE_BLOCKS):  # no vapour block
        missing = np.zeros((len(K.STATE_BLOCKS) - blocks.shape[0], blocks.shape[1]))
        state["blocks"] = np.vstack([blocks, missing])
    if "reference" not in state:
        state["reference"] = np.array(position, dtype=np.float64, order="C", copy=True)
    if "held" not in state:
        state["held"] = np.zeros((2, len(state["reference"]), 2))
    state.setdefault("auto_dt", np.nan)  # the automatic sub-steps' time step: not chosen
    return state


def upgrade_model_state(state: dict[str, Any]) -> dict[str, Any]:
    """A :meth:`poregrain.model.Model.get_state` dict of an older layout in today's (the
    module docstring lists them); any other dict is returned unchanged."""
    if not isinstance(state, dict) or "wall" not in state or "position" not in state:
        return state
    state = dict(state, wall=_padded(state["wall"], N_WALL))
    fluid = {k[len("fluid_") :]: v for k, v in state.items() if k.startswith("fluid_")}
    if fluid:
        fluid = upgrade_fluid_state(fluid, state["position"])
        state = {k: v for k, v in state.items() if not k.startswith("fluid_")}
        state.update({f"fluid_{k}": v for k, v in fluid.items()})
    return state


def is_format_1(file: Any) -> bool:
    """Whether an open output file has the layout of ``poregrain-output-1`` (a
    ``/timeseries`` group)."""
    h5py = _h5py()
    link = file.get("timeseries", getlink=True)
    return isinstance(link, h5py.HardLink) and isinstance(file["timeseries"], h5py.Group)


def series_group(file: Any) -> tuple[Any, list[str]]:
    """The HDF5 group that holds an open output file's time series, and their names
    (format 1: the ``/timeseries`` group; today: the root's variables on ``time``)."""
    if is_format_1(file):
        group = file["timeseries"]
        return group, list(group)
    return file, _series_names(file)
