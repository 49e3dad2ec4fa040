# Generates the golden .npy test vectors with NumPy (run: python3 gen_npy.py, numpy 2.x).
# The Rust tests compare rph's reader against these bytes and its writer byte-for-byte with them.
import numpy as np
from numpy.lib import format as f

def save(name, a, version=None):
    with open(name, "wb") as fh:
        f.write_array(fh, a, version=version, allow_pickle=False)

c = np.array([[1 + 2j, -3.5 + 0.25j, 0], [4, 5j, -6 - 7j]], dtype="<c16")
save("c16_2x3.npy", c)                                   # writer golden: write_field
save("c8_2x3.npy", c.astype("<c8"))
r = np.array([[0.5, -1.25, 3.0], [1e-3, 2.0, -0.0]])
save("f8_2x3.npy", r)                                    # writer golden: write_plane_f64
save("f4_2x3.npy", r.astype("<f4"))                      # writer golden: write_plane_f32
save("u1_2x3.npy", np.array([[0, 1, 2], [253, 254, 255]], dtype="u1"))  # writer golden: u8 plane
save("f8_2x3_fortran.npy", np.asfortranarray(r))
save("f4_2x2x3_fortran.npy", np.asfortranarray(np.arange(12, dtype="<f4").reshape(2, 2, 3)))
save("f8_1d.npy", np.array([1.0, 2.0, 3.0]))
save("f8_0d.npy", np.array(7.0))
save("f8_2x3_v2.npy", r, version=(2, 0))
save("f8_2x3_v3.npy", r, version=(3, 0))
save("f8_2x3_be.npy", r.astype(">f8"))
save("i4_2x3.npy", r.astype("<i4"))
