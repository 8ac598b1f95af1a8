#!/usr/bin/env python3
"""Fails on an #include that goes up the layer table of README.md ("Architecture"): a file of
src/<folder>/ may include headers of its own layer and of the layers below it, never above.
Module configuration headers (*_config.hpp, header-only settings) and the vocabulary of the base
layer may be named from anywhere below them (README, "Each module owns its configuration").
Usage: .ci/check-layers.py [SRC_DIR]; prints each violation as FILE:LINE: and exits 1."""
import pathlib
import re
import sys

# Bottom to top; folders in one tuple are one layer (they may include each other).
LAYERS = [
    ("base",),                           # vocabulary: describe(), typed errors
    ("model", "control", "reference"),   # physics core
    ("sim",),                            # closed loop, integration
    ("uq",),                             # sampling, statistics
    ("exec",),                           # parallel loop, atomic files, exit statuses, stop signal
    ("io", "config"),                    # study files, HDF5, the study aggregate
    ("campaign",),                       # campaigns, their store, worst-case search
    ("requirements",),                   # the study's requirements evaluated on campaign data
    ("report", "design", "tune", "margin", "synthesis"),  # analyses and commands built on campaigns
    ("app",),                            # the application's pipelines
    ("cli", "python"),                   # adapters
]
LEVEL = {folder: k for k, layer in enumerate(LAYERS) for folder in layer}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/([^"]+)"')


def main() -> int:
    src = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[1] / "src")
    bad = []
    for path in sorted(src.rglob("*")):
        if path.suffix not in (".hpp", ".cpp") or path.parent.name not in LEVEL:
            continue
        own = LEVEL[path.parent.name]
        for n, line in enumerate(path.read_text().splitlines(), 1):
            m = INCLUDE.match(line)
            if not m or m.group(1) not in LEVEL:
                continue
            folder, header = m.groups()
            if LEVEL[folder] > own and not header.endswith("_config.hpp"):
                bad.append(f"{path.relative_to(src.parent)}:{n}: {path.parent.name}/ ({'/'.join(LAYERS[own])}) "
                           f"includes {folder}/{header}, a layer above it ({'/'.join(LAYERS[LEVEL[folder]])})")
    for b in bad:
        print(b)
    if bad:
        print(f"check-layers: {len(bad)} include(s) go up the layer table (README.md, \"Architecture\")")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
