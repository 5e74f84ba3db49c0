"""PoreFluid and boundary-condition validation."""

import pytest

from poregrain.fluid import Drained, PartiallyDrained, PoreFluid, Undrained


def test_defaults_table1():
    f = PoreFluid()
    assert (f.compressibility, f.viscosity, f.density) == (4.5e-10, 1e-3, 1000.0)
    assert f.permeability(0.2) == pytest.approx(4.2875 * 4.6e-11)  # Eq. 24
    assert f.diffusivity(0.2) == pytest.approx(1.97225e-10 / (4.5e-10 * 1e-3 * 0.2))
    assert isinstance(f.bottom, Drained) and isinstance(f.top, Drained)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"compressibility": -1}, "fluid.compressibility = -1: must be > 0 [1/Pa]"),
        ({"viscosity": 0}, "fluid.viscosity = 0: must be > 0 [Pa s]"),
        ({"permeability_prefactor": -2e-11}, "fluid.permeability_prefactor = -2e-11"),
        ({"grid_spacing": 0}, "fluid.grid_spacing = 0"),
        ({"forcing": "magic"}, "fluid.forcing = 'magic'"),
        ({"mode": "loose"}, "fluid.mode = 'loose'"),
        ({"substeps": -1}, "fluid.substeps = -1"),
        ({"substeps": 1.5}, "fluid.substeps = 1.5"),
        ({"bottom": "drained"}, "fluid.bottom = 'drained'"),
        ({"permeability_floor": 1e-9, "permeability_cap": 1e-10}, "fluid.permeability_floor"),
    ],
)
def test_validation_names_field_value_and_range(kwargs, message):
    with pytest.raises(ValueError) as e:
        PoreFluid(**kwargs)
    assert message in str(e.value)


def test_boundary_conditions():
    assert Drained(pressure=5.0).pressure == 5.0
    assert Undrained() == Undrained()
    bc = PartiallyDrained(permeability=1e-14, thickness=1e-3)
    assert bc.conductance(1e-3) == pytest.approx(1e-8)
    with pytest.raises(ValueError, match=r"PartiallyDrained.thickness = -1: must be > 0 \[m\]"):
        PartiallyDrained(permeability=1e-14, thickness=-1)


def test_floor_and_cap():
    f = PoreFluid(permeability_floor=1e-9, permeability_cap=2e-9)
    assert f.permeability(0.2) == 1e-9
    assert f.permeability(0.99) == 2e-9
