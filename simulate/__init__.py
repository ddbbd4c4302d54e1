"""simulate: the soft-core molecular dynamics of Pica Ciamarra et al. (2004).

A projectile dropped into a 2D bed of bidisperse disks, with the paper's
contact law (:mod:`simulate.contact`), integrated by numba kernels over
neighbour lists. The public surface:

- configuration: :class:`ContactModel`, :class:`BedConfig`,
  :class:`ProjectileConfig`, :class:`SettleConfig`, :class:`Preset`,
  :data:`PRESETS`, :func:`get_preset`, :class:`DropConfig`
- beds: :class:`Bed`, :func:`prepare_bed`, :func:`prepare_preset_bed`, :func:`check_bed`
- runs: :func:`run_drop` (a :class:`granimpact.formats.Run`, read back with
  :func:`granimpact.formats.read_run`)
- the engine: :class:`Simulation`, :func:`binary_collision`
- footage: :func:`render_footage` (a run filmed as a high-speed camera would)
- speed: :func:`bench`
"""

from simulate.bed import Bed, check_bed, prepare_bed, prepare_preset_bed
from simulate.bench import bench
from simulate.config import (
    PRESETS,
    BedConfig,
    ContactModel,
    Preset,
    ProjectileConfig,
    SettleConfig,
    get_preset,
)
from simulate.contact import binary_collision
from simulate.footage import render_footage
from simulate.run import DropConfig, run_drop
from simulate.simulation import Simulation

__all__ = [
    "PRESETS", "Bed", "BedConfig", "ContactModel", "DropConfig", "Preset", "ProjectileConfig",
    "SettleConfig", "Simulation", "bench", "binary_collision", "check_bed", "get_preset",
    "prepare_bed", "prepare_preset_bed", "render_footage", "run_drop",
]
