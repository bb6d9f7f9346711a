#!/usr/bin/env python3
"""A master image of the built-in Cornell box by Mitsuba 3, a renderer nobody here wrote (PyPI
`mitsuba`, variant scalar_rgb, integrator `direct`, box pixel filter, independent sampler): the
scene, camera and film of `mitsuba.cornell_box()`, which raster/cornell_box.cpp transcribes
(tests/test_mitsuba_cornell.py checks that hab agrees with it).

  tools/mitsuba_master.py --width W --height H --spp N --seed S --out master.exr

Writes a float32 RGB OpenEXR file hab reads (hab render --master, hab sweep's "master":
{"renderer": "mitsuba"}), to a temporary name first, renamed when complete.
"""
import argparse
import os
import sys


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, required=True)
    parser.add_argument("--height", type=int, required=True)
    parser.add_argument("--spp", type=int, required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    for name in ("width", "height", "spp"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be at least 1")
    import mitsuba as mi
    import numpy as np
    import OpenEXR

    mi.set_variant("scalar_rgb")
    scene = mi.cornell_box()
    scene["integrator"] = {"type": "direct"}
    scene["sensor"]["film"]["width"] = args.width
    scene["sensor"]["film"]["height"] = args.height
    scene["sensor"]["film"]["rfilter"] = {"type": "box"}
    scene["sensor"]["sampler"] = {"type": "independent", "sample_count": args.spp}
    image = np.array(mi.render(mi.load_dict(scene), seed=args.seed), dtype=np.float32)[..., :3]
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
              "hab.scene": "cornell", "hab.method": "mitsuba master", "hab.spp_requested": str(args.spp),
              "hab.seed": str(args.seed), "hab.width": str(args.width), "hab.height": str(args.height),
              "hab.renderer": f"mitsuba {mi.__version__} scalar_rgb direct"}
    channels = {name: np.ascontiguousarray(image[..., k]) for k, name in enumerate("RGB")}
    temporary = f"{args.out}.tmp-{os.getpid()}"
    try:
        with OpenEXR.File(header, channels) as exr:
            exr.write(temporary)
        os.replace(temporary, args.out)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
