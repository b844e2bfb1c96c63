"""The Python module: the registry, a study run from Python equal to the CLI's files, a model
solved from Python equal to the CLI's per-node CSV, errors as exceptions, the sparse tangent."""
import csv
import os
import tempfile
import unittest

import numpy as np

import mssfem


def cantilever(res, E=1000.0, nu=0.3):
    """The cantilever study's problem (Fig. 12): 0.4 x 0.1 x 0.1 m, x = 0 clamped, gravity -y."""
    p = mssfem.Problem.box([0, 0, 0], [0.4, 0.1, 0.1], res)
    p.set_material(E=E, nu=nu, rho=0.0125)
    p.add_faces_on_plane("clamped_end", axis=0, value=0.0)
    p.fix("clamped_end")
    p.set_gravity([0, -9.81, 0])
    return p


def read_nodes(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    cols = lambda names: np.array([[float(r[n]) for n in names] for r in rows])  # noqa: E731
    return (cols(["x", "y", "z"]), cols(["ux", "uy", "uz"]), cols(["ux_ref", "uy_ref", "uz_ref"]),
            cols(["err_rel", "err_nrm"]))


class Module(unittest.TestCase):
    def test_registry_is_listed(self):
        names = mssfem.model_names()
        for n in ["baudet", "vangelder", "springs-volume", "mss-mc", "fem-q1", "fem-q1i", "fem-q2"]:
            self.assertIn(n, names)
        self.assertTrue(all(m["description"] for m in mssfem.models()))
        self.assertFalse(next(m for m in mssfem.models() if m["name"] == "fem-q1")["nonlinear"])

    def test_cantilever_from_python_equals_the_cli_files(self):
        # The CLI run through the module writes the per-node CSV; the same problem built and
        # solved from Python gives the same displacements (one code path: same numbers, to the
        # CSV's 17 significant digits), and node_errors reproduces its error columns.
        with tempfile.TemporaryDirectory() as out:
            mssfem.run_study("cantilever", out, model=["baudet", "mss-mc"],
                             resolutions=["4x1x1", "8x2x2"], no_large_load=True, quiet=True)
            for model in ["baudet", "mss-mc"]:
                x, u_cli, u_ref, err = read_nodes(os.path.join(out, f"cantilever_{model}_8x2x2.csv"))
                p = cantilever([8, 2, 2])
                np.testing.assert_allclose(p.nodes, x, rtol=0, atol=1e-15)
                u, _ = mssfem.solve(model, p)
                scale = np.abs(u_cli).max()
                self.assertLess(np.abs(u - u_cli).max(), 1e-12 * scale, model)
                e = mssfem.node_errors(p, u, u_ref)
                np.testing.assert_allclose(e["err_rel"], err[:, 0], rtol=1e-10, atol=1e-14)
                np.testing.assert_allclose(e["err_nrm"], err[:, 1], rtol=1e-10, atol=1e-14)

    def test_bad_input_raises_value_error_with_the_message(self):
        p = mssfem.Problem.box([0, 0, 0], [1, 1, 1], [1, 1, 1])
        with self.assertRaisesRegex(ValueError, r"Poisson's ratio nu = 0.7 \(must satisfy"):
            p.set_material(E=1.0, nu=0.7)
        with self.assertRaisesRegex(ValueError, "no-such-model.* is not registered"):
            mssfem.solve("no-such-model", cantilever([2, 1, 1]))
        with self.assertRaisesRegex(ValueError, "solved outside"):
            mssfem.build_model("fem-q1", cantilever([2, 1, 1]))
        self.assertNotEqual(mssfem.run("cantilever", "--nu", "2", "--quiet"), 0)

    def test_read_hex_mesh_equals_the_box(self):
        # A 4x1x1 beam written as legacy VTK with its x = 0 faces tagged 1: the same nodes,
        # bricks and set, and the same solution. Dyadic lengths, so that the brick sizes the
        # reader takes from the corners are exactly L / n (an ulp off, the beam's conditioning
        # would amplify them to ~1e-10 of max |u|).
        p = mssfem.Problem.box([0, 0, 0], [0.5, 0.125, 0.125], [4, 1, 1])
        p.set_material(E=1000.0, nu=0.3, rho=0.0125)
        p.add_faces_on_plane("clamped_end", axis=0, value=0.0)
        p.fix("clamped_end")
        p.set_gravity([0, -9.81, 0])
        vtk_order = [0, 1, 3, 2, 4, 5, 7, 6]
        x0_face = [0, 4, 6, 2]  # corners of a brick's x = 0 face
        bricks = p.bricks
        quads = [b[x0_face] for b in bricks if np.all(p.nodes[b[x0_face], 0] == 0.0)]
        with tempfile.TemporaryDirectory() as out:
            path = os.path.join(out, "box.vtk")
            with open(path, "w") as f:
                f.write("# vtk DataFile Version 3.0\nbox\nASCII\nDATASET UNSTRUCTURED_GRID\n")
                f.write(f"POINTS {p.num_nodes} double\n")
                f.writelines(" ".join(repr(float(c)) for c in x) + "\n" for x in p.nodes)
                n = len(bricks) + len(quads)
                f.write(f"CELLS {n} {9 * len(bricks) + 5 * len(quads)}\n")
                f.writelines("8 " + " ".join(str(v) for v in b[vtk_order]) + "\n" for b in bricks)
                f.writelines("4 " + " ".join(str(v) for v in q) + "\n" for q in quads)
                f.write(f"CELL_TYPES {n}\n" + "12\n" * len(bricks) + "9\n" * len(quads))
                f.write(f"CELL_DATA {n}\nSCALARS set int 1\nLOOKUP_TABLE default\n")
                f.write("0\n" * len(bricks) + "1\n" * len(quads))
            q = mssfem.read_hex_mesh(path)
            with self.assertRaisesRegex(ValueError, "mesh file '.*missing.vtu': no such file"):
                mssfem.read_hex_mesh(os.path.join(out, "missing.vtu"))
        np.testing.assert_allclose(q.nodes, p.nodes, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(q.bricks, p.bricks)
        self.assertEqual(q.sets["1"], p.sets["clamped_end"])
        q.set_material(E=1000.0, nu=0.3, rho=0.0125)
        q.fix("1")
        q.set_gravity([0, -9.81, 0])
        u_p, _ = mssfem.solve("baudet", p)
        u_q, _ = mssfem.solve("baudet", q)
        self.assertLess(np.abs(u_p - u_q).max(), 1e-12 * np.abs(u_p).max())

    def test_tangent_is_minus_the_force_derivative(self):
        # Central differences of the forces at a deformed state (truncation ~h^2, round-off
        # ~eps |f| / h): agreement to 1e-6 of |K|.
        p = cantilever([4, 1, 1])
        m = mssfem.build_model("springs-volume", p)
        x = m.rest_positions + 1e-3 * np.sin(np.arange(m.rest_positions.size))
        K = mssfem.tangent(m, x).toarray()
        self.assertEqual(K.shape, (3 * p.num_nodes, 3 * p.num_nodes))
        np.testing.assert_allclose(K, K.T, atol=1e-10 * np.abs(K).max())
        h = 1e-6
        for j in [0, 7, 29]:
            e = np.zeros_like(x)
            e[j] = h
            fd = -(m.forces(x + e) - m.forces(x - e)) / (2 * h)
            self.assertLess(np.abs(fd - K[:, j]).max(), 1e-6 * np.abs(K).max())


if __name__ == "__main__":
    unittest.main()
