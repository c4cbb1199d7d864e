"""The receivers' curl operator (mpsfdm.shared.lattice.curl_operator) against the whole-field
curl it replaces in the samplers (node_curl: numpy.gradient over the node arrays, mirror rows
padded beyond symmetry planes)."""
import itertools

import numpy as np

from mpsfdm.shared.lattice import curl_operator, lattice_interpolator, node_curl

SIDES = [("z", 0), ("z", 1), ("x", 0), ("x", 1)]


def test_curl_operator_is_the_whole_field_curl_at_the_points():
    """On random (z, x) node fields of 3-9 nodes a side, for every set of symmetry planes (none
    to all four), the operator's curl at random points, at corners and on edges equals node_curl
    interpolated there, to 1e-14 of the largest value: one-sided differences at free edges,
    central over the even mirror image on symmetry planes, at both ends of both axes."""
    rng = np.random.default_rng(0)
    h = 0.37
    for (nz, nx), k in itertools.product([(3, 3), (4, 7), (9, 5)], range(len(SIDES) + 1)):
        for mirrored in itertools.combinations(SIDES, k):
            ux, uz = rng.standard_normal((2, nz, nx))
            points = [(rng.uniform(0, (nx - 1) * h), rng.uniform(0, (nz - 1) * h)) for _ in range(6)]
            points += [(0.0, 0.0), ((nx - 1) * h, (nz - 1) * h), (h, 0.0), (0.0, (nz - 1) * h), ((nx - 1) * h, h)]
            idx, w = lattice_interpolator(points, h, {"z": nz, "x": nx}, ("z", "x"))
            of_ux, of_uz = curl_operator(idx, w, (nz, nx), h, mirrored)
            want = np.sum(w * node_curl(ux, uz, h, mirrored).ravel()[idx], axis=1)
            got = of_ux @ ux.ravel() + of_uz @ uz.ravel()
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-14 * np.abs(want).max(), err_msg=str(mirrored))
