"""Parameters of the wake simulator: one table of names, types, ranges and descriptions.

The shipped ``config/wake_sim.yaml`` (a ROS 2 params file) holds the defaults with their sources.
``PARAMETERS`` is what a node declares (description and range per name); ``load_params`` merges the
file with overrides into a flat dict and ``validate_params`` checks it, naming any bad entry.
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

from fowt_hil_dynamics.params import ParamSpec, read_ros_params, validate

DEFAULT_PARAMS_FILE = resources.files('fowt_wake_sim') / 'config' / 'wake_sim.yaml'


PARAMETERS: dict[str, ParamSpec] = {
    'geometry_file': ParamSpec(str, "rig geometry YAML; '' = fowt_hil_dynamics default"),
    'free_stream_speed_full_scale': ParamSpec(float, 'mean free stream, full scale (m/s)',
                                                     2.0, 60.0),
    'turbulence_intensity': ParamSpec(float, 'free-stream std(u)/mean(u)', 0.0, 0.3),
    'turbulence_length_scale': ParamSpec(float, 'von Karman length scale of u (m)', 0.01, 20.0),
    'air_density': ParamSpec(float, 'air density (kg/m^3)', 0.5, 2.0),
    'seed': ParamSpec(int, 'random seed of the turbulence fields', 0, 2**32 - 1),
    'time_step': ParamSpec(float, 'field step and wake-plane interval (s)', 1e-4, 0.05),
    'grid_spacing_d': ParamSpec(float, 'field grid spacing across the flow (D)', 0.02, 0.5),
    'field_half_width_d': ParamSpec(float, 'field half width in y (D)', 0.5, 10.0),
    'field_half_height_d': ParamSpec(float, 'field half height about the hub (D)', 0.55, 5.0),
    'upstream_extent_d': ParamSpec(float, 'field start upstream of WT1 (D)', 0.0, 20.0),
    'wake_length_d': ParamSpec(float, 'wake tracked this far behind WT1 (D)', 1.0, 50.0),
    'ct_max': ParamSpec(float, 'upper clip of the thrust coefficient', 0.0, 0.99),
    'wake_alpha': ParamSpec(float, 'near-wake length: alpha of the ambient-turbulence term',
                            0.0, 5.0),
    'wake_beta': ParamSpec(float, 'near-wake length: beta of the wake-added (shear) turbulence '
                           'term', 1e-3, 5.0),
    'wake_ka': ParamSpec(float, 'far-wake growth k = ka TI + kb: ka', 0.0, 5.0),
    'wake_kb': ParamSpec(float, 'far-wake growth k = ka TI + kb: kb, the growth without '
                         'ambient turbulence', 0.0, 1.0),
    'near_wake_lobe_radius_d': ParamSpec(float, 'double-Gaussian lobe radius at the rotor (D)',
                                                0.0, 0.5),
    'near_wake_lobe_width_d': ParamSpec(float, 'lobe standard deviation at the rotor (D)',
                                               0.01, 0.5),
    'added_ti_centre': ParamSpec(float, 'wake-added TI at the centre, reference point', 0.0, 1.0),
    'added_ti_edge': ParamSpec(float, 'wake-added TI at r = D/2, reference point', 0.0, 1.0),
    'added_ti_reference_distance_d': ParamSpec(float, 'distance of the reference point (D)',
                                                      0.1, 50.0),
    'added_ti_reference_ct': ParamSpec(float, 'Ct of the reference point', 0.01, 0.99),
    'added_ti_induction_exponent': ParamSpec(float, 'Crespo-Hernandez induction exponent',
                                                    0.0, 5.0),
    'added_ti_distance_exponent': ParamSpec(float, 'Crespo-Hernandez distance exponent', -5.0, 0.0),
    'added_ti_onset_d': ParamSpec(float, 'added TI held constant closer than this (D)', 0.01, 50.0),
    'wake_turbulence_length_scale': ParamSpec(float, 'von Karman scale of wake eddies (m)',
                                                     0.01, 20.0),
    'meander_wavelength_d': ParamSpec(float, 'shortest meandering eddy (D)', 0.1, 100.0),
    'probe_line_x_d': ParamSpec(list, 'x of the hot-wire lines from WT1 (D)', -20.0, 50.0),
    'probe_line_half_span_d': ParamSpec(float, 'half span of each line (D)', 0.0, 10.0),
    'probe_line_points': ParamSpec(int, 'points per line', 2, 1001),
    'probe_point_x_d': ParamSpec(list, 'x of single probes from WT1 (D)', -20.0, 50.0),
    'probe_point_y_d': ParamSpec(list, 'y of single probes (D)', -10.0, 10.0),
}


def validate_params(params: dict[str, Any]) -> dict[str, Any]:
    """Check a flat dict holding every name of ``PARAMETERS`` and no other; returns a clean copy."""
    clean = validate(PARAMETERS, params, 'wake_sim')
    if len(clean['probe_point_x_d']) != len(clean['probe_point_y_d']):
        raise ValueError("parameters 'probe_point_x_d' and 'probe_point_y_d' differ in length")
    if clean['added_ti_edge'] < clean['added_ti_centre']:
        raise ValueError("parameter 'added_ti_edge' must not be below 'added_ti_centre'")
    return clean


def load_params(path: str | Path | None = None, overrides: dict[str, Any] | None = None
                ) -> dict[str, Any]:
    """Defaults from ``path`` (``None``: shipped file), updated by ``overrides``, validated."""
    params = read_ros_params(path or Path(str(DEFAULT_PARAMS_FILE)))
    params.update(overrides or {})
    return validate_params(params)
