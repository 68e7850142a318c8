"""The body-on-corners layout (theory §9.7) against the models it generalises."""

import numpy as np
import pytest

import regensus as rs
from regensus.mechanics.corners import corner_layout, generalised_accelerations


@pytest.mark.parametrize("model", ["full", "half"])
def test_vehicle_mass_matrix_is_the_linear_models(model):
    # oracle: Vehicle.mass_matrix (theory §9.1), the linear model's M; the same sums, so 1e-12 relative
    v = rs.Vehicle.from_preset("generic_sedan_emd", model=model)
    L = corner_layout(v)
    np.testing.assert_allclose(L.mass, v.mass_matrix(), rtol=1e-12, atol=0)
    np.testing.assert_allclose(L.stroke_map, v.stroke_map(), rtol=0, atol=0)
    # the static tire loads add to the car's weight (m_s + 4 m_u) g: 1e-12 relative
    p = v.params
    np.testing.assert_allclose(L.static_load.sum(), (p.m_s + 2 * p.m_u_f + 2 * p.m_u_r) * 9.80665, rtol=1e-12)


def test_quarter_car_is_the_one_corner_vehicle():
    car = rs.QuarterCar.from_preset("li2019_car")
    L = corner_layout(car)
    assert L.corners == ("qc",) and L.body_dofs == ("z",)
    # oracle: the quarter car's closed-form accelerations (theory §1.1): with r_s the suspension force and
    # r_u = t − r_s, a_s = ((m_u + b) r_s + b r_u)/det, a_u = (b r_s + (m_s + b) r_u)/det; 1e-13 relative
    p = car.params
    b = p.inertance
    det = p.m_s * p.m_u + b * (p.m_s + p.m_u)
    r_s, t = 123.4, -56.7
    qdd = np.empty(2)
    generalised_accelerations(
        L.mass_inv, L.stroke_map, L.anti_roll, 1, np.zeros(1), np.array([r_s]), np.array([t]), np.empty(2), qdd
    )
    r_u = t - r_s
    np.testing.assert_allclose(
        qdd, [((p.m_u + b) * r_s + b * r_u) / det, (b * r_s + (p.m_s + b) * r_u) / det], rtol=1e-13
    )


def test_layout_refuses_other_objects():
    with pytest.raises(rs.ParameterError, match="QuarterCar or a Vehicle"):
        corner_layout("li2019_car")
