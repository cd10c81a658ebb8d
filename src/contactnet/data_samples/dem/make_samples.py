"""Make the bundled DEM samples with the built-in DEM (contactnet.dem).

Run from anywhere: ``python make_samples.py [name ...]``. Each sample is a
contactnet Parquet dataset directory written beside this script; the seeds and
every parameter are below and in each dataset's provenance. Units
d_p = m_p = g = 1. Times are far shorter than the paper's (ramp 940
sqrt(d_p/g), KE/particle 1e-11): the packings are brought to rest by a
viscous drag switched on once they have jammed (``settle_drag``).
"""

import sys
from pathlib import Path

from contactnet.dem import (
    ensemble,
    isotropic_compression,
    plane_shear,
    point_force,
    silo,
    uniaxial_compression,
)

HERE = Path(__file__).resolve().parent

SAMPLES = {
    # 8 configurations of the paper's 2-D isotropic compression (sigma = 2.45)
    "dem-isotropic-2d": lambda: ensemble(
        isotropic_compression,
        range(8),
        n_particles=300,
        dim=2,
        stress=2.45,
        ramp_time=20.0,
        max_time=120.0,
        ke_threshold=1e-12,
        settle_drag=2.0,
    ),
    "dem-isotropic-3d": lambda: ensemble(
        isotropic_compression,
        range(3),
        n_particles=300,
        dim=3,
        stress=2.45,
        ramp_time=20.0,
        max_time=120.0,
        ke_threshold=1e-10,
        settle_drag=2.0,
        wall_mass=30.0,
    ),
    "dem-uniaxial-2d": lambda: ensemble(
        uniaxial_compression,
        range(2),
        n_particles=300,
        dim=2,
        stress=0.75,
        ramp_time=20.0,
        max_time=160.0,
        ke_threshold=1e-12,
        settle_drag=2.0,
    ),
    "dem-shear-2d": lambda: plane_shear(
        300, dim=2, seed=0, stress=0.75, wall_velocity=0.2, ramp_time=10.0, strain=2.0, n_frames=3
    ),
    "dem-silo-2d": lambda: silo(
        300,
        dim=2,
        seed=0,
        width=10.0,
        pour_fraction=0.3,
        pour_height=10.0,
        gap=4.0,
        max_time=60.0,
        ke_threshold=1e-12,
        settle_drag=2.0,
    ),
    "dem-silo-3d": lambda: silo(
        300,
        dim=3,
        seed=0,
        width=6.0,
        depth=6.0,
        pour_fraction=0.3,
        pour_height=8.0,
        gap=4.0,
        max_time=60.0,
        ke_threshold=1e-10,
        settle_drag=2.0,
    ),
    "dem-point-force-2d": lambda: point_force(
        300,
        dim=2,
        seed=0,
        width=20.0,
        force=1.0,
        pour_fraction=0.3,
        pour_height=8.0,
        gap=4.0,
        max_time=60.0,
        load_time=30.0,
        ke_threshold=1e-12,
        settle_drag=2.0,
    ),
}

if __name__ == "__main__":
    names = sys.argv[1:] or list(SAMPLES)
    for name in names:
        ds = SAMPLES[name]()
        ds.provenance["source_files"] = ["make_samples.py"]
        ds.provenance["sample"] = name
        ds.to_parquet(HERE / name, overwrite=True)
        print(f"wrote {name}: {len(ds)} frame(s)", flush=True)
