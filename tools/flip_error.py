#!/usr/bin/env python3
"""Mean FLIP error of a test image against a reference, by the reference implementation
(PyPI flip-evaluator, NVIDIA's FLIP), in its LDR mode on display images (ALGORITHM.md §11).

hab calls it (cli/error_measures.cpp) with both images on standard input: a first line
"WIDTH HEIGHT\\n", then the reference and the test image as float32 RGB, row-major, each already
the display image srgb(clamp(L, 0, 1)). It prints one JSON object: {"flip": mean} and, with
--map FILE.npy, saves the per-pixel error map there. Any failure prints {"error": "..."} and
exits 1.
"""
import json
import sys


def main(argv):
    try:
        import numpy as np
        import flip_evaluator
    except ImportError as error:
        print(json.dumps({"error": f"FLIP needs numpy and flip-evaluator (tools/requirements.txt): {error}"}))
        return 1
    header = sys.stdin.buffer.readline().split()
    if len(header) != 2:
        print(json.dumps({"error": "expected 'WIDTH HEIGHT' on the first line"}))
        return 1
    width, height = int(header[0]), int(header[1])
    count = width * height * 3
    data = np.frombuffer(sys.stdin.buffer.read(), dtype=np.float32)
    if data.size != 2 * count:
        print(json.dumps({"error": f"expected {2 * count} floats, got {data.size}"}))
        return 1
    reference = data[:count].reshape(height, width, 3).copy()
    test = data[count:].reshape(height, width, 3).copy()
    error_map, mean, _ = flip_evaluator.evaluate(reference, test, "LDR", inputsRGB=True, applyMagma=False)
    if "--map" in argv:
        np.save(argv[argv.index("--map") + 1], error_map[:, :, 0])
    print(json.dumps({"flip": float(mean)}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
