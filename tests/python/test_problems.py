"""The Python module's geometries, field loads, studies, finite-strain reference and motion:
each against a fact that does not depend on the module (the CLI's files, the patch test, a
box, mass normalisation, the static equilibrium a damped motion settles to)."""
import csv
import os
import tempfile
import unittest

import numpy as np

import mssfem


def read_u(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return np.array([[float(r[c]) for c in ["ux", "uy", "uz"]] for r in rows])


def cube_stl(path):
    """The unit cube as an ASCII STL, outward normals (12 triangles)."""
    v = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    with open(path, "w") as f:
        f.write("solid cube\n")
        for a, b, c, d in quads:
            for t in [(a, b, c), (a, c, d)]:
                f.write(" facet normal 0 0 0\n  outer loop\n")
                f.writelines(f"   vertex {v[i][0]} {v[i][1]} {v[i][2]}\n" for i in t)
                f.write("  endloop\n endfacet\n")
        f.write("endsolid cube\n")


class Problems(unittest.TestCase):
    def test_a_study_problem_from_python_equals_the_cli_files(self):
        # The shear beam built by mssfem.study is the CLI's: its solve equals the per-node CSV.
        with tempfile.TemporaryDirectory() as out:
            mssfem.run_study("shear-beam", out, model="baudet", resolutions="2x2x6",
                             no_large_load=True, quiet=True)
            u_cli = read_u(os.path.join(out, "shear-beam_baudet_2x2x6.csv"))
        s = mssfem.study("shear-beam")
        self.assertEqual(s.resolutions[0], "2x2x6")
        u, _ = mssfem.solve("baudet", s.problem("2x2x6"))
        self.assertLess(np.abs(u - u_cli).max(), 1e-12 * np.abs(u_cli).max())
        with self.assertRaisesRegex(ValueError, "resolution '3x3x3' is not one of 2x2x6"):
            s.problem("3x3x3")
        with self.assertRaisesRegex(ValueError, "study 'beam' is unknown"):
            mssfem.study("beam")

    def test_patch_test_on_a_mapped_block_with_a_displacement_field(self):
        # A distorted block, every face held at u = A x (a homogeneous strain): the Q1 brick
        # passes the patch test, so every interior node has u = A x too, to round-off (1e-10 of
        # max |u|: the solve's relative accuracy on a 27-brick mesh is ~1e-14).
        corners = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1.3, 1.1, 0],
                            [0, 0, 1], [1, 0.2, 1.1], [-0.2, 1, 1], [1, 1, 1.2]])
        p = mssfem.Problem.mapped_block(corners, [3, 3, 3])
        self.assertEqual(sorted(p.sets), ["s1=0", "s1=1", "s2=0", "s2=1", "s3=0", "s3=1"])
        p.set_material(E=1000.0, nu=0.3)
        A = 1e-3 * np.array([[1.0, 0.2, 0.0], [0.1, -0.5, 0.3], [0.0, 0.4, 0.7]])
        for face in p.sets:
            p.fix_field(face, lambda x: A @ x)
        u, _ = mssfem.solve("fem-q1", p)
        exact = p.nodes @ A.T
        self.assertLess(np.abs(u - exact).max(), 1e-10 * np.abs(exact).max())

    def test_a_constant_traction_field_equals_the_uniform_traction(self):
        loads = []
        for field in [False, True]:
            p = mssfem.Problem.box([0, 0, 0], [0.4, 0.1, 0.1], [4, 1, 1])
            p.set_material(E=1000.0, nu=0.3)
            p.add_faces_on_plane("end", axis=0, value=0.0)
            p.add_faces_where("tip", lambda c: c[0] > 0.4 - 1e-9)
            p.fix("end")
            if field:
                p.add_traction_field("tip", lambda x: [0.0, -2.0, 0.5])
            else:
                p.add_traction("tip", [0.0, -2.0, 0.5])
            loads.append(p.nodal_loads())
        np.testing.assert_allclose(loads[1], loads[0], rtol=0, atol=1e-15)
        with self.assertRaisesRegex(ValueError, "must return 3 numbers"):
            p.add_traction_field("tip", lambda x: [1.0, 2.0])
        with self.assertRaisesRegex(ValueError, "raised ZeroDivisionError"):
            p.set_body_force(lambda x: [1 / 0, 0, 0])

    def test_a_voxelized_cube_is_the_box(self):
        with tempfile.TemporaryDirectory() as out:
            path = os.path.join(out, "cube.stl")
            cube_stl(path)
            v = mssfem.Problem.voxelized_surface(path, 0.25)
            with self.assertRaisesRegex(ValueError, "brick_size must be > 0"):
                mssfem.Problem.voxelized_surface(path, 0.0)
        b = mssfem.Problem.box([0, 0, 0], [1, 1, 1], [4, 4, 4])
        self.assertEqual(v.num_bricks, 64)
        # Same nodes (the voxelizer's may come in another order): compare sorted rows.
        key = lambda x: x[np.lexsort(x.T[::-1])]  # noqa: E731
        np.testing.assert_allclose(key(v.nodes), key(b.nodes), rtol=0, atol=1e-12)


class FiniteStrain(unittest.TestCase):
    def test_at_a_small_load_the_finite_strain_reference_is_the_linear_one(self):
        # At strains of ~1e-5 the geometric nonlinearity changes u by ~1e-5 of itself; both
        # references refine the same mesh to 1e-3, so they agree far below the tolerance.
        p = mssfem.Problem.box([0, 0, 0], [0.1, 0.1, 0.3], [2, 2, 6])
        p.set_material(E=1.0, nu=0.3)
        p.add_faces_on_plane("base", axis=2, value=0.0)
        p.add_faces_on_plane("top", axis=2, value=0.3)
        p.fix("base")
        p.add_traction_resultant("top", [2e-8, 0, 0])
        lin = mssfem.reference(p)
        fs = mssfem.finite_strain_reference(p, law="neo-hookean")
        self.assertTrue(fs["converged"])
        self.assertEqual(fs["law"], "neo-hookean")
        scale = np.abs(lin["u"]).max()
        self.assertLess(np.abs(fs["u"] - lin["u"]).max(), 1e-4 * scale)
        with self.assertRaisesRegex(ValueError, "law 'rubber' is not one of"):
            mssfem.finite_strain_reference(p, law="rubber")


class Motion(unittest.TestCase):
    def cantilever(self, res=(4, 1, 1)):
        p = mssfem.study("cantilever").problem("x".join(str(n) for n in res))
        return p

    def test_damped_motion_settles_to_the_static_solution(self):
        # Implicit Euler damps the motion (the lowest mode, ~30 Hz, by ~0.5 a step at
        # dt = 0.01 s): after 200 steps the displacement is the static equilibrium's to the
        # Newton tolerance (1e-10 relative residual), well within 1e-7 of max |u|.
        p = self.cantilever()
        u_static, _ = mssfem.solve("baudet", p)
        d = mssfem.simulate("baudet", p, integrator="implicit_euler", dt=0.01, steps=200,
                            record_every=50)
        self.assertEqual(d["u"].shape, (5, p.num_nodes, 3))
        np.testing.assert_allclose(d["time"], [0, 0.5, 1.0, 1.5, 2.0], rtol=1e-12)
        self.assertLess(np.abs(d["u"][-1] - u_static).max(), 1e-7 * np.abs(u_static).max())
        self.assertEqual(d["u"][0].max(), 0.0)  # from rest

    def test_explicit_motion_conserves_energy(self):
        # Velocity Verlet at 0.9 of the stable step: the total energy (0 at release) stays
        # within 1 % of the largest strain energy reached (symplectic: bounded, O(dt^2) error).
        p = self.cantilever()
        d = mssfem.simulate("baudet", p, steps=3000, record_every=10)
        self.assertEqual(d["linear_solver"], "explicit")
        self.assertLess(d["dt"], d["stable_dt"])
        drift = np.abs(np.array(d["total_energy"])).max()
        self.assertLess(drift, 1e-2 * max(d["strain_energy"]))
        with self.assertRaisesRegex(ValueError, "steps = 0 must be >= 1"):
            mssfem.simulate("baudet", p, steps=0)
        with self.assertRaisesRegex(ValueError, "integrator 'rk4' is unknown"):
            mssfem.simulate("baudet", p, integrator="rk4")

    def test_motion_reads_the_model_options(self):
        # The keywords of simulate and transient are the model's options: Baudet without its
        # corrective forces is a different model (its springs alone), and at equal settings the
        # implicit motion settles to that model's own static solution.
        p = self.cantilever()
        u_none, _ = mssfem.solve("baudet", p, corrective="none")
        u_def, _ = mssfem.solve("baudet", p)
        self.assertGreater(np.abs(u_none - u_def).max(), 1e-6 * np.abs(u_def).max())
        d = mssfem.simulate("baudet", p, integrator="implicit_euler", dt=0.01, steps=200,
                            record_every=200, corrective="none")
        self.assertLess(np.abs(d["u"][-1] - u_none).max(), 1e-7 * np.abs(u_none).max())
        with self.assertRaisesRegex(ValueError, "simulate: 'corective' is not a model option"):
            mssfem.simulate("baudet", p, steps=1, corective="none")
        with self.assertRaisesRegex(ValueError, r"transient\(tets_per_brick=...\)"):
            mssfem.transient("vangelder", p, duration=0.01, tets_per_brick=7)

    def test_lumped_mode_shapes_are_mass_normalised(self):
        # phi^T M phi = 1 with the model's own lumped masses, and the frequencies ascend.
        p = self.cantilever((8, 2, 2))
        r = mssfem.modes("springs-volume", p, n=4)
        m = mssfem.build_model("springs-volume", p).masses
        self.assertEqual(r["shapes"].shape, (4, p.num_nodes, 3))
        self.assertTrue(np.all(np.diff(r["frequency_hz"]) >= 0))
        for phi in r["shapes"]:
            self.assertAlmostEqual(float(np.sum(m[:, None] * phi * phi)), 1.0, places=10)


if __name__ == "__main__":
    unittest.main()
