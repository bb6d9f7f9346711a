"""The studies' EXR reader: an RGB image (hab's "RGB" channel, or R, G, B) as float64 H x W x 3."""
import numpy as np
import OpenEXR


def read_rgb(path):
    with OpenEXR.File(str(path)) as f:
        c = f.channels()
        if "RGB" in c:
            return np.asarray(c["RGB"].pixels, dtype=np.float64)
        return np.stack([np.asarray(c[k].pixels, dtype=np.float64) for k in "RGB"], axis=-1)
