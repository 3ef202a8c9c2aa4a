# %% [markdown]
# # dem from Python: a coarse UCS and a 2 MPa triaxial test
#
# A notebook-style script (each `# %%` is a cell; it runs as a plain script too, and CI runs
# it): pack a coarse specimen, run two tests on it, read the curves as numpy arrays and the
# summaries as dicts. Coarse (Rmin 2 mm, about 300 disks, 1 % of axial strain at 0.5 /s), so
# it takes seconds, not the 13 minutes of the paper-sized specimen.
#
# Set-up, once, from the repository: `pip install ./python` (and pandas for `.to_pandas()`).

# %%
import sys
import tempfile
from pathlib import Path

import dem

print("dem", dem.__version__)
work = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="dem-example-"))
work.mkdir(parents=True, exist_ok=True)

# %% Pack the specimen once.
spec = dem.pack(rmin=2.0, seed=1, threads=1, out=work / "coarse.txt").out

# %% A UCS test and a triaxial test of the 12 % cement sandstone, bond tensile strength 5 MPa.
fast = dict(specimen=spec, material="sandstone-12", strain_rate=0.5, max_strain=0.01, threads=1)
ucs = dem.uniaxial(out=work / "ucs", **fast)
tri = dem.triaxial(confining=2.0, set={"pb_ten": 5}, out=work / "tri", **fast)

# %% The summaries are summary.json as dicts; the curves are curve.csv by column.
for run in (ucs, tri):
    s = run.summary
    print(
        f"{s['test']:>9} at {s['confining_mpa']} MPa: peak q {s['peak_deviatoric_mpa']:.2f} MPa "
        f"at axial strain {s['axial_strain_at_peak']:.4f}, E {s['youngs_modulus_mpa'] / 1e3:.1f} GPa"
    )
    c = run.curve
    print(f"  {len(c)} points; q from {c.deviatoric_mpa.min():.2f} to {c.deviatoric_mpa.max():.2f} MPa")

# %% Bad input raises with the CLI's own message (the flag, the value, the accepted range).
try:
    dem.uniaxial(specimen=spec, max_strain=2.0, out=work / "bad")
except dem.InputError as e:
    print("refused:", e)

# %% With pandas installed, a curve is a DataFrame.
try:
    df = tri.curve.to_pandas()
    print(df[["axial_strain", "deviatoric_mpa", "volumetric_strain"]].tail(3))
except ImportError:
    print("(pandas not installed: .to_pandas() needs it)")
