"""The block bootstrap through a real run: every measure of the paper with `bootstrap: 300` on a
small biaxial test of granpipe's DEM (the quickstart's protocol at 500 disks, compacted loosely). Every interval column a measure declares is written, with lo <= hi,
around its statistic where both are finite; none is written without the parameter; the
intervals are the same bits at -j 1 and -j 2 and with discrete_metric on 2 threads; the
statistics themselves are those of a run without it. Usage: bootstrap_run.py BUILD_DIR WORK_DIR (Debian's /usr/bin/python3: h5py)."""

import os
import subprocess
import sys

import h5py
import numpy as np

BUILD, WORK = sys.argv[1], sys.argv[2]
PROFILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples", "paper",
                       "report_profile.yaml")
GRANPIPE = os.path.join(BUILD, "granpipe")
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def pipeline(name, boot, jobs_dm=1, block=4.0, figures=False):
    params = f"bootstrap: {boot}, bootstrap_block: {block}"
    text = f"""source: {{format: h5md, path: {WORK}/t.h5, rates: finite_difference, rate_interval: 100}}
nodes:
  coordination: {{plugin: coordination, params: {{min_contacts: 2, {params}}}}}
  mean_field: {{plugin: mean_field}}
  fabric: {{plugin: fabric, inputs: {{graph: coordination}}, params: {{{params}}}}}
  stress: {{plugin: particle_stress, inputs: {{coordination: coordination.particles}}, params: {{{params}}}}}
  rotation: {{plugin: rotation, inputs: {{coordination: coordination.particles}}, params: {{{params}}}}}
  void_cells: {{plugin: void_cells, inputs: {{graph: coordination}}, params: {{{params}}}}}
  deformation:
    plugin: cell_gradient
    inputs: {{cells: void_cells.cells, vertices: void_cells.vertices}}
    params: {{{params}}}
  motion: {{plugin: discrete_metric, inputs: {{graph: coordination}}, params: {{rho_max: 4, threads: {jobs_dm}, {params}}}}}
output: {{dir: {WORK}/{name}, want: [coordination, fabric, stress, rotation, void_cells, deformation, motion]{", figures: [svg], report: {profile: " + PROFILE + "}" if figures else ""}}}
"""
    path = os.path.join(WORK, name + ".yaml")
    with open(path, "w") as f:
        f.write(text)
    return path


def run(name, boot, jobs=1, jobs_dm=1, block=4.0, figures=False):
    p = pipeline(name, boot, jobs_dm, block, figures)
    r = subprocess.run([GRANPIPE, "run", p, "-j", str(jobs), "-q"], capture_output=True, text=True)
    check(r.returncode == 0, f"{name}: exit {r.returncode}: {r.stderr[-2000:]}")
    return h5py.File(os.path.join(WORK, name, "results.h5"), "r")


def declared_intervals(plugin):
    """The interval columns (name ending _lo/_hi, optional) of a plugin's scalars, from
    `granpipe describe`."""
    out = subprocess.run([GRANPIPE, "describe", plugin], capture_output=True, text=True).stdout
    names = []
    for line in out.splitlines():
        word = line.strip().split(" ")[0] if line.strip() else ""
        if (word.endswith("_lo") or word.endswith("_hi")) and "(optional)" in line:
            names.append(word)
    return names


os.makedirs(WORK, exist_ok=True)
with open(os.path.join(WORK, "scene.yaml"), "w") as f:
    # FIRE and a loose imbalance: the sanitizer build steps about 50 times slower.
    f.write("""particles: {count: 500, dimension: 2, diameter: {min: 0.56, max: 1.7}, seed: 3, solid_fraction: 0.4}
material: {kn: 1.0e4, kt: 1.0e4, friction: 0.5, local_damping: 0.7, density: 1.0}
time_step: 0.2
skin: 0.1
stages:
  - {name: compaction, type: compaction, friction: 0.0, relaxation: fire, mean_stress: 5.0e-4, tolerance: 0.05, unbalanced: 2.0e-2, steps: 400000}
  - {name: biaxial, strain: {yy: -0.004}, stress: {xx: initial}, steps: 6000}
output: {trajectory: t.h5, frames_every: 2000, rate_interval: 100}
""")
subprocess.run([GRANPIPE, "simulate", os.path.join(WORK, "scene.yaml"), "--out", WORK, "-q"], check=True,
               capture_output=True)

on = run("on", 300, figures=True)
off = run("off", 0, figures=True)
two = run("two", 300, jobs=2, jobs_dm=2)
wide = run("wide", 300, block=8.0)
tiny = run("tiny", 300, block=0.5)

plugins = {"coordination": "coordination", "fabric": "fabric", "stress": "particle_stress",
           "rotation": "rotation", "void_cells": "void_cells", "deformation": "cell_gradient",
           "motion": "discrete_metric"}
for node, plugin in plugins.items():
    names = declared_intervals(plugin)
    check(len(names) >= 2, f"{plugin}: declares no interval columns")
    if plugin == "discrete_metric":  # the per-rho flattening of the rho table's columns
        names = [n for n in names if any(f"_rho{r}_" in n for r in (1, 2, 3, 4))]
    scalars = on[f"nodes/{node}/scalars"]
    for name in names:
        check(name in scalars, f"{node}: {name} not written with bootstrap on")
        check(name not in off[f"nodes/{node}/scalars"], f"{node}: {name} written with bootstrap 0")
        if name not in scalars:
            continue
        a = scalars[name][...]
        b = two[f"nodes/{node}/scalars"][name][...]
        check(np.array_equal(a, b, equal_nan=True), f"{node}: {name} differs at -j 2")
    for name in [n for n in names if n.endswith("_lo")]:
        hi_name = name[:-3] + "_hi"
        stat_name = name[:-3]
        if name not in scalars or stat_name not in scalars:
            continue
        lo, hi, stat = scalars[name][...], scalars[hi_name][...], scalars[stat_name][...]
        finite = np.isfinite(lo) & np.isfinite(hi) & np.isfinite(stat)
        check(finite.any(), f"{node}: {name} never finite")
        check(bool(np.all(lo[finite] <= hi[finite])), f"{node}: {name} above its _hi")
        # The percentile interval of a mean or a share contains the estimate; a Std's or a
        # Cov's may sit beside it (its bootstrap distribution is skewed), so only means here.
        if "mean" in name or "frac" in name:
            slack = 1e-12 * np.maximum(1.0, np.abs(stat[finite]))
            inside = (lo[finite] - slack <= stat[finite]) & (stat[finite] <= hi[finite] + slack)
            check(bool(np.all(inside)), f"{node}: {stat_name} outside [{name}, {hi_name}]")
    # The statistics themselves do not depend on the bootstrap.
    for name in off[f"nodes/{node}/scalars"]:
        a, b = off[f"nodes/{node}/scalars"][name][...], scalars[name][...]
        check(np.array_equal(a, b, equal_nan=True), f"{node}: {name} changed by the bootstrap")

# The report draws each interval as a band under its series (a filled curve between _lo and
# _hi), and none without them.
for fig in ["coordination_topology", "stress_conformity", "deformation_conformity"]:
    with open(os.path.join(WORK, "on", "figures", fig + ".gp")) as f:
        check("filledcurves" in f.read(), f"{fig}: no band with the bootstrap on")
    with open(os.path.join(WORK, "off", "figures", fig + ".gp")) as f:
        check("filledcurves" not in f.read(), f"{fig}: a band without the bootstrap")

# The report's comparison table gives each number its interval, "4.11 [4.09, 4.12]".
def number_row(run, column):
    with open(os.path.join(WORK, run, "report.html")) as f:
        html = f.read()
    i = html.find("coordination.scalars." + column)
    return html[html.rfind("<tr", 0, i):i] if i >= 0 else ""


row_on, row_off = number_row("on", "n_eff_mean"), number_row("off", "n_eff_mean")
check(row_on != "" and row_off != "", "report.html lacks the n_eff_mean number")
check("[" in row_on and "]" in row_on, f"no interval beside n_eff_mean: {row_on[-300:]}")
check("[" not in row_off, f"an interval without the bootstrap: {row_off[-300:]}")

# The block size reaches the measures (its effect at paper size: bench/README.md,
# "The bootstrap's cost and its block size"; the widening by correlated blocks is tested on
# derived sets in sdk_bootstrap_test).
def width(f):
    s = f["nodes/coordination/scalars"]
    return float(np.nansum(s["n_eff_mean_hi"][...] - s["n_eff_mean_lo"][...]))


check(width(wide) != width(tiny), "bootstrap_block changes nothing")
print(f"n_eff_mean interval widths summed over frames: block 0.5 {width(tiny):.4f}, "
      f"4 {width(on):.4f}, 8 {width(wide):.4f}")

if failures:
    print(f"{len(failures)} failure(s)")
    sys.exit(1)
print("ok")
