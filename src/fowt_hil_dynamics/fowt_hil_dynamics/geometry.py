"""Rig geometry at model scale, loaded from the one geometry file (``config/rig_geometry.yaml``).

Used by every node that needs a height or an offset (rig, estimator, wake) so that they agree.
A user may point to another file with the ``geometry_file`` parameter of those nodes.
"""
from __future__ import annotations

import dataclasses
import math
from importlib import resources
from pathlib import Path

import yaml

DEFAULT_GEOMETRY_FILE = resources.files('fowt_hil_dynamics') / 'config' / 'rig_geometry.yaml'


@dataclasses.dataclass(frozen=True)
class TurbineGeometry:
    """Heights above the platform reference point (the pitch pivot) and offsets, model scale
    (m, rad)."""

    z_pivot: float
    z_hub: float
    x_hub: float
    z_load_cell: float
    shaft_tilt: float
    rotor_diameter: float
    tower_base_height: float

    @property
    def hub_arm(self) -> float:
        """Lever arm (m) of the pitch rate in the hub velocity: z_hub - z_pivot."""
        return self.z_hub - self.z_pivot

    @property
    def rotor_area(self) -> float:
        """Rotor swept area (m^2)."""
        return math.pi * self.rotor_diameter**2 / 4.0


@dataclasses.dataclass(frozen=True)
class FarmLayout:
    """Turbine positions in the tunnel frame, model scale (m)."""

    spacing_d: float
    wt1_x: float
    wt1_y: float
    wt2_y: float


@dataclasses.dataclass(frozen=True)
class RnaNominal:
    """Nominal physical rotor-nacelle on the load cell (kg, m, kg m^2 about its CoG)."""

    mass: float
    x_cog: float
    z_cog: float
    iyy_cog: float


@dataclasses.dataclass(frozen=True)
class RigGeometry:
    turbine: TurbineGeometry
    farm: FarmLayout
    rna: RnaNominal
    source: str

    def turbine_x(self, index: int) -> float:
        """Neutral x (m) of turbine ``index`` (1 or 2) in the tunnel frame."""
        if index not in (1, 2):
            raise ValueError(f'turbine index must be 1 or 2, got {index}')
        return self.farm.wt1_x + (index - 1) * self.farm.spacing_d * self.turbine.rotor_diameter


def _build(cls, section: dict, name: str, source: str):
    fields = {f.name for f in dataclasses.fields(cls)}
    missing = fields - set(section)
    unknown = set(section) - fields
    if missing or unknown:
        raise ValueError(f'{source}: section {name!r}: missing {sorted(missing)}, '
                         f'unknown {sorted(unknown)}')
    values = {}
    for key in fields:
        value = float(section[key])
        if value != value or value in (float('inf'), float('-inf')):
            raise ValueError(f'{source}: {name}.{key} must be finite, got {section[key]!r}')
        values[key] = value
    return cls(**values)


def load_geometry(path: str | Path | None = None) -> RigGeometry:
    """Load and validate the geometry file; ``None`` or ``''`` gives the shipped default."""
    source = Path(path) if path else Path(str(DEFAULT_GEOMETRY_FILE))
    try:
        data = yaml.safe_load(source.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f'cannot read geometry file {source}: {exc}') from exc
    if not isinstance(data, dict):
        raise ValueError(f'{source}: not a YAML mapping')
    for name in ('turbine', 'farm', 'rna'):
        if not isinstance(data.get(name), dict):
            raise ValueError(f'{source}: missing section {name!r}')
    geom = RigGeometry(
        turbine=_build(TurbineGeometry, data['turbine'], 'turbine', str(source)),
        farm=_build(FarmLayout, data['farm'], 'farm', str(source)),
        rna=_build(RnaNominal, data['rna'], 'rna', str(source)),
        source=str(source),
    )
    if geom.turbine.rotor_diameter <= 0 or geom.rna.mass <= 0 or geom.farm.spacing_d <= 0:
        raise ValueError(f'{source}: rotor_diameter, rna.mass and farm.spacing_d must be > 0')
    return geom
