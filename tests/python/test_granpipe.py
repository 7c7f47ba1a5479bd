"""The granpipe Python package, by Debian's /usr/bin/python3 with h5py and pandas:
run a pipeline from Python, read its results as DataFrames, and check them against the
run's own CSV series and results.h5. Usage: test_granpipe.py BUILD_DIR WORK_DIR."""

import os
import subprocess
import sys
import unittest

import h5py
import numpy as np
import pandas as pd

import granpipe

BUILD, WORK = sys.argv[1], sys.argv[2]


def write(path, text):
    with open(path, "w") as f:
        f.write(text)


class GranpipePackage(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        os.makedirs(WORK, exist_ok=True)
        cls.traj = os.path.join(WORK, "t.h5")
        subprocess.run([os.path.join(BUILD, "granpipe-pack"), "-o", cls.traj, "-n", "300",
                        "--frames", "3", "--seed", "4"], check=True, capture_output=True)
        cls.pipeline = os.path.join(WORK, "p.yaml")
        write(cls.pipeline, f"""source: {{format: h5md, path: {cls.traj}}}
nodes:
  coordination: {{plugin: coordination}}
  mean_field: {{plugin: mean_field}}
  stress: {{plugin: particle_stress, inputs: {{coordination: coordination.particles}}}}
output: {{dir: {WORK}/out, want: [coordination, mean_field, stress]}}
""")
        os.environ["GRANPIPE_BIN"] = os.path.join(BUILD, "granpipe")
        cls.r = granpipe.run(cls.pipeline, jobs=2)

    def test_run_returns_the_results_it_wrote(self):
        self.assertEqual(os.path.realpath(self.r.path), os.path.realpath(f"{WORK}/out/results.h5"))
        self.assertEqual(self.r.nodes, ["coordination", "mean_field", "stress"])
        self.assertTrue(self.r.failures.empty)
        self.assertIn("granpipe_version", self.r.provenance)

    def test_timings_give_every_frame_and_node_its_cost(self):
        t = self.r.timings
        self.assertEqual(list(t["position"]), [0, 1, 2, 3])
        for node in ("coordination", "mean_field", "stress"):
            self.assertTrue((t[f"{node}_seconds"] > 0).all(), t)
            self.assertTrue((t[f"{node}_peak_bytes"] == -1).all(), "-j 2: not measured")
        self.assertTrue((t["read_seconds"] > 0).all())

    def test_a_series_is_the_csv_with_units_and_strain(self):
        s = self.r.series("coordination")
        # round_trip: pandas' default float parser is off by an ulp now and then.
        csv = pd.read_csv(f"{WORK}/out/series/coordination.csv", float_precision="round_trip")
        self.assertEqual(len(s), 4)  # granpipe-pack's frame 0 and 3 more
        np.testing.assert_array_equal(s["step"].to_numpy(), csv["step"].to_numpy())
        np.testing.assert_allclose(s["n_mean"].to_numpy(), csv["n_mean"].to_numpy(), rtol=0)
        self.assertEqual(s.attrs["units"]["n_mean"], "contacts")
        for c in ("strain_xx", "strain_yy", "strain_xy"):
            self.assertIn(c, s)
            np.testing.assert_allclose(s[c].to_numpy(), csv[c].to_numpy(), rtol=0, atol=0)
        # A tensor column flattened by its components' names.
        m = self.r.series("mean_field")
        with h5py.File(self.r.path, "r") as f:
            L = f["nodes/mean_field/scalars/L"][...]
        np.testing.assert_array_equal(m["L_xy"].to_numpy(), L[:, 1])
        self.assertEqual(m.attrs["units"]["L_xy"], "1/time")
        # An enumeration comes as its labels.
        self.assertTrue(set(m["rates"]) <= {"none", "velocity", "finite_difference"}, m["rates"])
        self.assertEqual(list(m["rates"]), list(pd.read_csv(f"{WORK}/out/series/mean_field.csv")["rates"]))

    def test_a_per_particle_table_carries_the_ids(self):
        t = self.r.table("stress", "particles", frame=2)
        with h5py.File(self.traj, "r") as f:
            ids = f["particles/all/id/value"][2]
        np.testing.assert_array_equal(t["id"].to_numpy(), ids)
        self.assertEqual(len(t), 300)
        self.assertIn("stress_yy", t)
        self.assertEqual(t.attrs["units"]["p"], "stress")

    def test_frames_hold_the_cell_and_strain(self):
        fr = self.r.frames
        self.assertEqual(list(fr.columns[:4]), ["position", "index", "step", "time"])
        for c in ("volume", "cell_xx", "strain_yy", "log_strain_yy", "mean_field_xy"):
            self.assertIn(c, fr)
        self.assertEqual(fr["strain_yy"].iloc[0], 0.0)

    def test_a_broken_pipeline_raises_with_the_exit_code(self):
        bad = os.path.join(WORK, "bad.yaml")
        with open(self.pipeline) as f:
            write(bad, f.read().replace("plugin: coordination", "plugin: coordnation"))
        with self.assertRaises(granpipe.RunError) as e:
            granpipe.run(bad)
        self.assertEqual(e.exception.exit_code, 2)
        self.assertIn("did you mean 'coordination'", str(e.exception))

    def test_the_example_script_plots_a_series(self):
        script = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python",
                              "plot_series.py")
        png = os.path.join(WORK, "series.png")
        subprocess.run([sys.executable, script, f"{WORK}/out", png], check=True,
                       capture_output=True, env={**os.environ})
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        self.assertGreater(os.path.getsize(png), 10000)

    def frame_arrays(self, k):
        """Frame k of the trajectory as a user would hand it over: ids mapped to rows."""
        with h5py.File(self.traj, "r") as f:
            ids = f["particles/all/id/value"][k]
            pairs = f["connectivity/contacts/value"][k]
            keep = pairs[:, 0] >= 0  # H5MD's fill value -1 pads the contact list
            row = {int(i): r for r, i in enumerate(ids)}
            particles = {"id": ids, "position": f["particles/all/position/value"][k],
                         "radius": f["particles/all/radius/value"][k]}
            contacts = {"i": np.array([row[int(a)] for a in pairs[keep, 0]]),
                        "j": np.array([row[int(b)] for b in pairs[keep, 1]]),
                        "shift": f["connectivity/contacts_shift/value"][k][keep],
                        "force": f["connectivity/contacts_force/value"][k][keep]}
            h = f["particles/all/box/edges/value"][k]
            origin = f["particles/all/box/offset/value"][k]
        return particles, contacts, h, origin

    def test_a_plugin_on_arrays_gives_what_the_run_gave(self):
        if os.environ.get("GRANPIPE_EXPECT_MODULE") != "ON":
            self.skipTest("this build has no _granpipe module (sanitizer or fuzz build)")
        particles, contacts, h, origin = self.frame_arrays(2)
        c = granpipe.measure("coordination", particles, contacts, cell=h, origin=origin)
        run_n = self.r.table("coordination", "particles", frame=2)["n"].to_numpy()
        np.testing.assert_array_equal(c["particles"]["n"], run_n)
        self.assertEqual(c["scalars"]["n_mean"][0], self.r.series("coordination")["n_mean"][2])
        self.assertEqual(c["graph"]["shift"].shape[1], 2)  # a vector column: (rows, d)
        # A measure fed by another's output, as a pipeline wires them.
        s = granpipe.measure("particle_stress", particles, contacts, cell=h, origin=origin,
                             inputs={"coordination": c["particles"]})
        run = self.r.table("stress", "particles", frame=2)
        np.testing.assert_array_equal(s["particles"]["p"], run["p"].to_numpy())
        self.assertEqual(s["particles"]["stress"].shape, (300, 2, 2))
        np.testing.assert_array_equal(s["particles"]["stress"][:, 1, 0], run["stress_yx"].to_numpy())
        self.assertIn("fabric", granpipe.plugins())

    def test_a_plugin_on_arrays_refuses_what_a_run_refuses(self):
        if os.environ.get("GRANPIPE_EXPECT_MODULE") != "ON":
            self.skipTest("this build has no _granpipe module (sanitizer or fuzz build)")
        particles, contacts, h, origin = self.frame_arrays(1)
        with self.assertRaises(ImportError) as e:
            granpipe.measure("coordnation", particles, contacts, cell=h)
        self.assertIn("did you mean 'coordination'", str(e.exception))
        with self.assertRaises(ValueError) as e:
            granpipe.measure("coordination", particles, contacts, cell=h, params={"min_contact": 2})
        self.assertIn("no parameter 'min_contact'; parameters: min_contacts", str(e.exception))
        with self.assertRaises(ValueError) as e:
            granpipe.measure("coordination", particles, contacts, cell=h, params={"min_contacts": -3})
        self.assertIn("min_contacts", str(e.exception))
        bad = dict(contacts, shift=contacts["shift"][:, :1])
        with self.assertRaises(ValueError) as e:
            granpipe.measure("coordination", particles, bad, cell=h)
        self.assertIn("contacts.shift: 1 values a row; a vector in 2D has 2", str(e.exception))
        with self.assertRaises(ValueError) as e:
            granpipe.measure("fabric", particles, contacts, cell=h)
        self.assertIn("input 'graph' (edge rows) is not given", str(e.exception))

    def test_missing_things_are_named(self):
        with self.assertRaises(KeyError) as e:
            self.r.series("fabric")
        self.assertIn("nodes/fabric/scalars", str(e.exception))
        with self.assertRaises(FileNotFoundError):
            granpipe.open(os.path.join(WORK, "nowhere"))


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
