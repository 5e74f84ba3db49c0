"""HDF5Writer, readers and summary.json, with a synthetic model (no physics needed).

``FakeModel``, ``FakeSimulation`` and ``make_run`` are shared by the other output tests
(test_xarray_view, test_vtk, test_plot).
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest

from poregrain.write.hdf5 import HDF5Writer, read_metadata, read_snapshot, read_timeseries
from poregrain.write.summary import default_steady_from, write_summary

h5py = pytest.importorskip("h5py")


class FakeModel:
    """Grains on a jittered lattice between two rows of wall grains, with contacts
    (some across the periodic boundary) and, optionally, a pressure field."""

    def __init__(self, nx: int = 12, ny: int = 6, fluid: bool = True, seed: int = 0) -> None:
        rng = np.random.default_rng(seed)
        self.fluid = fluid
        self.time = 0.0
        self.lx = 1e-2
        r = self.lx / nx / 2
        self.y_bottom, self.y_top = 0.0, (ny + 1) * 2 * r
        xs = (np.arange(nx) + 0.5) * 2 * r
        free = np.array([(x, (j + 1) * 2 * r) for j in range(ny) for x in xs])
        free[:, 0] += rng.uniform(-0.2, 0.2, len(free)) * r
        bottom = np.column_stack([xs, np.full(nx, self.y_bottom)])
        top = np.column_stack([xs, np.full(nx, self.y_top)])
        self.position = np.vstack([free, bottom, top])
        self.position[:, 0] %= self.lx
        n = len(self.position)
        self.radius = r * rng.uniform(0.9, 1.05, n)
        self.group = np.concatenate([np.zeros(len(free)), np.ones(nx), np.full(nx, 2)]).astype(
            np.int8
        )
        self.velocity = rng.normal(size=(n, 2)) * 1e-3
        self.omega = rng.normal(size=n)
        # contacts: horizontal neighbours in each row (the last wraps around x) + vertical
        rows = np.arange(n).reshape(ny + 2, nx)[[ny, *range(ny), ny + 1]]
        pairs = [(row[i], row[(i + 1) % nx]) for row in rows for i in range(nx)]
        pairs += [(rows[j, i], rows[j + 1, i]) for j in range(ny + 1) for i in range(nx)]
        self.pairs = np.array(pairs, dtype=np.int64)
        self.normal_force = rng.uniform(0.1, 10.0, len(self.pairs))
        self.gx = (np.arange(8) + 0.5) * self.lx / 8
        self.gy = np.linspace(self.y_bottom, self.y_top, 5)

    def advance(self, dt: float) -> None:
        self.time += dt

    def diagnostics(self) -> dict[str, float]:
        t = self.time
        d = {
            "porosity": 0.2 + 0.01 * np.tanh(t / 0.1) + 0.002 * np.sin(60 * t),
            "wall_height": self.y_top - self.y_bottom,
            "shear_stress": 3e6 + 1e5 * np.sin(40 * t),
            "normal_stress": 5e6,
            "friction": 0.6 + 0.02 * np.sin(40 * t),
            "coordination": 3.9,
            "kinetic_energy": 1e-6,
        }
        if self.fluid:
            d.update(
                pressure_mean=1e5 * np.sin(30 * t),
                pressure_min=-2e5,
                pressure_max=3e5,
                porosity_rate=0.1 / np.cosh(t / 0.1) ** 2 + 0.12 * np.cos(60 * t),
            )
        return {k: float(v) for k, v in d.items()}

    def snapshot(self) -> dict[str, np.ndarray]:
        stress = np.zeros(len(self.radius))
        np.add.at(stress, self.pairs[:, 0], self.normal_force)
        np.add.at(stress, self.pairs[:, 1], self.normal_force)
        s = {
            "position": self.position.copy(),
            "radius": self.radius.copy(),
            "velocity": self.velocity * (1 + self.time),
            "omega": self.omega.copy(),
            "group": self.group.copy(),
            "contact_stress": stress * 1e5 * (1 + self.time),
            "contact_pairs": self.pairs.copy(),
            "contact_normal_force": self.normal_force.copy(),
            "contact_tangential_force": 0.3 * self.normal_force,
            "time": self.time,
            "box_length": self.lx,
            "y_bottom": self.y_bottom,
            "y_top": self.y_top,
        }
        if self.fluid:
            xx, yy = np.meshgrid(self.gx, self.gy)
            s["pressure"] = (
                1e6 * np.sin(2 * np.pi * xx / self.lx) * np.cos(yy / self.y_top + self.time)
            )
            s["porosity_field"] = 0.2 + 0.01 * np.cos(2 * np.pi * xx / self.lx)
            s["grid_x"] = self.gx.copy()
            s["grid_y"] = self.gy.copy()
        return s


class Clock:
    def __init__(self) -> None:
        self.time = 0.0
        self.iteration = 0


class FakeSimulation:
    """Calls its writers the way ``Simulation.run`` does: step, clock += 1, writers whose
    schedule fires, and at the end every writer once more (the last step is written)."""

    def __init__(self, model: FakeModel, dt: float = 1e-3) -> None:
        self.model = model
        self.dt = dt
        self.clock = Clock()
        self.writers: list = []
        self.config = {"grains": {"n": 96}, "fluid": {"viscosity": 1e-3}}
        self.seed = 7

    def add(self, op) -> None:
        self.writers.append(op)

    def run(self, n_steps: int, finalize: bool = True) -> None:
        for _ in range(n_steps):
            self.model.advance(self.dt)
            self.clock.iteration += 1
            self.clock.time = self.clock.iteration * self.dt
            for w in self.writers:
                if w.schedule(self.clock):
                    w(self)
        if finalize:
            for w in self.writers:
                w(self)  # the last step is always written
                w.finalize(self)


def make_run(directory: Path, fluid: bool = True, steps: int = 200, snapshot_every: int = 50):
    """A run folder with output.h5 (and summary.json) from the fake model."""
    sim = FakeSimulation(FakeModel(fluid=fluid))
    sim.add(HDF5Writer(directory, schedule=5, snapshot_schedule=snapshot_every))
    sim.run(steps)
    return directory


def test_timeseries_round_trip(tmp_path):
    make_run(tmp_path, steps=100, snapshot_every=50)
    ts = read_timeseries(tmp_path)
    assert list(ts)[:2] == ["time", "iteration"]
    np.testing.assert_array_equal(ts["iteration"], np.arange(5, 101, 5))
    np.testing.assert_allclose(ts["time"], ts["iteration"] * 1e-3)
    model = FakeModel()
    model.time = 0.1
    np.testing.assert_allclose(ts["friction"][-1], model.diagnostics()["friction"])
    assert {"pressure_mean", "porosity_rate", "coordination"} <= set(ts)
    with h5py.File(tmp_path / "output.h5") as f:
        assert f["shear_stress"].attrs["units"] == "Pa"  # netCDF layout: series at the root
        assert "friction" in f["friction"].attrs["long_name"]
        assert f["time"].maxshape == (None,)
        assert f.attrs["Conventions"] == "CF-1.8"


def test_snapshot_round_trip(tmp_path):
    make_run(tmp_path, steps=100, snapshot_every=50)
    s = read_snapshot(tmp_path, index=-1)
    assert s["index"] == 1 and s["iteration"] == 100
    model = FakeModel()
    model.time = 0.1
    ref = model.snapshot()
    for key in ("position", "radius", "group", "contact_pairs", "grid_y"):
        np.testing.assert_array_equal(s[key], ref[key])
    np.testing.assert_allclose(s["pressure"], ref["pressure"], rtol=1e-12)
    assert s["group"].dtype == np.int8
    assert s["time"] == pytest.approx(0.1)
    assert s["box_length"] == pytest.approx(1e-2)
    first = read_snapshot(tmp_path / "output.h5", 0)
    assert first["iteration"] == 50
    with pytest.raises(IndexError):
        read_snapshot(tmp_path, 5)
    with h5py.File(tmp_path / "output.h5") as f:
        assert f["pressure"].attrs["units"] == "Pa"  # (snapshot_time, y, x) at the root
        assert f["pressure"].shape == (2, *ref["pressure"].shape)
        assert f["snapshots/000000/radius"].attrs["units"] == "m"
        assert f["snapshots/000000"].attrs["time"] == pytest.approx(0.05)


def test_metadata_and_summary(tmp_path):
    make_run(tmp_path, steps=100)
    meta = read_metadata(tmp_path)
    assert meta["config"]["fluid"]["viscosity"] == 1e-3
    assert meta["seed"] == 7 and meta["dt"] == pytest.approx(1e-3)
    assert meta["poregrain_version"]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["seed"] == 7
    assert summary["units"]["friction"] == "1"
    ts = read_timeseries(tmp_path)
    steady = ts["time"] >= default_steady_from(ts["time"])
    assert summary["headline"]["friction"]["mean"] == pytest.approx(ts["friction"][steady].mean())
    assert "pressure_mean" in summary["headline"]


def test_summary_steady_from_and_no_fluid(tmp_path):
    t = np.linspace(0, 1, 101)
    ts = {"time": t, "friction": np.where(t < 0.295, 0.0, 0.5), "porosity": np.full(101, 0.2)}
    path = write_summary(tmp_path, {"a": np.float64(1.0)}, "0.1.0", None, 1e-6, ts, 0.295)
    s = json.loads(path.read_text())
    assert s["headline"]["friction"] == pytest.approx(
        {"mean": 0.5, "std": 0.0, "min": 0.5, "max": 0.5, "n": 71}
    )
    assert "pressure_mean" not in s["headline"]
    assert s["steady_from"] == 0.295 and s["steady_from_rule"] == "given"
    assert not list(tmp_path.glob(".summary-*"))  # no temporary left behind


def test_custom_outputs_and_units(tmp_path):
    sim = FakeSimulation(FakeModel(fluid=False))
    outputs = {"mu": lambda m: m.diagnostics()["friction"], "pos0": lambda m: m.position[0]}
    sim.add(HDF5Writer(tmp_path / "x.h5", outputs=outputs, schedule=10, units={"mu": "1"}))
    sim.run(30)
    ts, attrs = read_timeseries(tmp_path / "x.h5", with_attrs=True)
    assert set(ts) == {"time", "iteration", "mu", "pos0"}
    assert ts["pos0"].shape == (3, 2)
    assert attrs["mu"]["units"] == "1"


def test_no_duplicate_last_row(tmp_path):
    make_run(tmp_path, steps=100, snapshot_every=50)  # 100 is on both schedules
    ts = read_timeseries(tmp_path)
    assert np.count_nonzero(ts["iteration"] == 100) == 1
    with h5py.File(tmp_path / "output.h5") as f:
        assert sorted(f["snapshots"]) == ["000000", "000001"]


def test_forced_last_step_is_written(tmp_path):
    make_run(tmp_path, steps=103, snapshot_every=50)
    ts = read_timeseries(tmp_path)
    assert ts["iteration"][-1] == 103
    assert read_snapshot(tmp_path)["iteration"] == 103


def test_killed_run_leaves_readable_file(tmp_path):
    sim = FakeSimulation(FakeModel())
    writer = HDF5Writer(tmp_path, schedule=5, snapshot_schedule=20)
    sim.add(writer)
    sim.run(42, finalize=False)  # no finalize, file still open in "w" mode
    ts = read_timeseries(tmp_path)  # a second handle reads the flushed rows
    assert ts["iteration"][-1] == 40
    writer.close()


@pytest.mark.parametrize("ended_by_checkpoint", [False, True])
def test_resume_matches_unbroken_run(tmp_path, ended_by_checkpoint):
    unbroken = tmp_path / "unbroken"
    make_run(unbroken, steps=200, snapshot_every=50)

    resumed = tmp_path / "resumed"
    sim = FakeSimulation(FakeModel())
    writer = HDF5Writer(resumed, schedule=5, snapshot_schedule=50)
    sim.add(writer)
    sim.run(63, finalize=False)
    if ended_by_checkpoint:  # wall-time stop: the last step (63) is written, then checkpoint
        writer(sim)
    state = pickle.loads(pickle.dumps(writer.get_state()))
    checkpoint_clock = (sim.clock.time, sim.clock.iteration)
    model_time = sim.model.time
    sim.run(30, finalize=False)  # work after the checkpoint that the kill loses
    writer.close()

    sim2 = FakeSimulation(FakeModel())
    sim2.clock.time, sim2.clock.iteration = checkpoint_clock
    sim2.model.time = model_time
    writer2 = pickle.loads(pickle.dumps(HDF5Writer(resumed, schedule=5, snapshot_schedule=50)))
    writer2.set_state(state)
    sim2.add(writer2)
    sim2.run(200 - 63)

    a, b = read_timeseries(unbroken), read_timeseries(resumed)
    assert set(a) == set(b)
    for key in a:
        np.testing.assert_allclose(b[key], a[key], rtol=1e-12, atol=0)
    with h5py.File(unbroken / "output.h5") as fa, h5py.File(resumed / "output.h5") as fb:
        assert sorted(fa["snapshots"]) == sorted(fb["snapshots"])
        for name in fa["snapshots"]:
            assert (
                fa["snapshots"][name].attrs["iteration"] == fb["snapshots"][name].attrs["iteration"]
            )


# ---------------------------------------------------------------- with the real Simulation
class SimModel(FakeModel):
    """FakeModel speaking the Simulation's model protocol (time = steps * dt, exactly)."""

    dt = 1e-3

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.steps = 0

    def advance(self, n_steps: int, dt: float) -> int:
        self.steps += n_steps
        self.time = self.steps * self.dt
        return n_steps

    def get_state(self) -> dict:
        return {"steps": self.steps}

    def set_state(self, state: dict) -> None:
        self.steps = state["steps"]
        self.time = self.steps * self.dt

    def check(self) -> None:
        pass


def _real_run(directory, stop, checkpoints, pickup=False, checkpoint_at_end=False):
    from poregrain.simulation import Simulation
    from poregrain.write.checkpoint import Checkpointer

    sim = Simulation(SimModel(), dt=1e-3, stop_iteration=stop, checkpoint_at_end=checkpoint_at_end)
    sim.add(HDF5Writer(directory, schedule=7, snapshot_schedule=30, summary=False))
    sim.add(Checkpointer(checkpoints, schedule=50))
    sim.run(pickup=pickup)
    return sim


@pytest.mark.parametrize("checkpoint_at_end", [False, True])
def test_real_simulation_resume_is_identical(tmp_path, checkpoint_at_end):
    pytest.importorskip("poregrain.write.checkpoint")
    _real_run(tmp_path / "a", 200, tmp_path / "ca")
    ts = read_timeseries(tmp_path / "a")
    assert ts["iteration"][0] == 0 and ts["iteration"][-1] == 200  # initial and last step
    assert np.count_nonzero(ts["iteration"] == 200) == 1

    # first leg stops at 120 (a forced row at 120); the latest checkpoint is at 100 or,
    # with checkpoint_at_end, at 120 (and then the forced row must not survive the resume)
    _real_run(tmp_path / "b", 120, tmp_path / "cb", checkpoint_at_end=checkpoint_at_end)
    assert read_timeseries(tmp_path / "b")["iteration"][-1] == 120
    _real_run(tmp_path / "b", 200, tmp_path / "cb", pickup=True)

    a, b = read_timeseries(tmp_path / "a"), read_timeseries(tmp_path / "b")
    assert set(a) == set(b)
    for key in a:
        np.testing.assert_array_equal(b[key], a[key])
    with (
        h5py.File(tmp_path / "a" / "output.h5") as fa,
        h5py.File(tmp_path / "b" / "output.h5") as fb,
    ):
        its_a = [fa["snapshots"][n].attrs["iteration"] for n in sorted(fa["snapshots"])]
        its_b = [fb["snapshots"][n].attrs["iteration"] for n in sorted(fb["snapshots"])]
        assert its_a == its_b
