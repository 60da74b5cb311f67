#!/usr/bin/env python3
"""Writes the malformed sample files of this folder (run from anywhere; they are committed).

Each file has one defect; expected.txt pairs it with the message satdem must print. Files whose
defect is not the checksum carry a correct FNV-1a 64 checksum, so that the reader reaches the
defect itself."""
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def fnv1a64(data: bytes) -> int:
    h = 14695981039346656037
    for b in data:
        h ^= b
        h = (h * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


def body(spheres=None, lines=None, magic="satdem-sample 1", lo="0 0 0", hi="0.03 0.03 0.06", ir="1.5"):
    lines = lines if lines is not None else ["0.01 0.01 0.01 0.003", "0.02 0.02 0.03 0.004", "0.015 0.015 0.05 0.002"]
    spheres = len(lines) if spheres is None else spheres
    text = f"{magic}\nspheres {spheres}\nbox_lo {lo}\nbox_hi {hi}\nseed 1\ninteraction_radius {ir}\n# x_m y_m z_m radius_m\n"
    return text + "".join(l + "\n" for l in lines)


def signed(text: str) -> bytes:
    data = text.encode()
    return data + f"fnv1a64 {fnv1a64(data):016x}\n".encode()


CASES = {
    "wrong_magic.satdem": (signed(body(magic="satdem-sampel 1")), "not a satdem sample file"),
    "wrong_version.satdem": (signed(body(magic="satdem-sample 7")), "unsupported sample format version 7"),
    "count_too_high.satdem": (signed(body(spheres=5)), "declares 5 spheres but the file has 3 sphere lines"),
    "count_too_low.satdem": (signed(body(spheres=1)), "declares 1 spheres but the file has 3 sphere lines"),
    "bad_checksum.satdem": (signed(body())[:-3] + b"00\n", "checksum mismatch"),
    "edited_after_signing.satdem": (signed(body()).replace(b"0.02 0.02 0.03", b"0.02 0.02 0.04"), "checksum mismatch"),
    "nan_centre.satdem": (signed(body(lines=["0.01 nan 0.01 0.003", "0.02 0.02 0.03 0.004"])), "is not finite"),
    "inf_radius.satdem": (signed(body(lines=["0.01 0.01 0.01 inf"])), "is not finite"),
    "negative_radius.satdem": (signed(body(lines=["0.01 0.01 0.01 -0.003", "0.02 0.02 0.03 0.004"])),
                               "sphere 0: radius -0.003 must be > 0"),
    "zero_radius.satdem": (signed(body(lines=["0.01 0.01 0.01 0", "0.02 0.02 0.03 0.004"])), "radius 0 must be > 0"),
    "outside_box.satdem": (signed(body(lines=["0.01 0.01 0.01 0.003", "0.029 0.02 0.03 0.004"])),
                           "sphere 1 (centre [0.029, 0.02, 0.03], radius 0.004) is not inside the box"),
    "inverted_box.satdem": (signed(body(lo="0 0 0.07")), "box_hi must exceed box_lo on every axis (axis 2)"),
    "interaction_radius_below_one.satdem": (signed(body(ir="0.5")), "interaction_radius = 0.5 must be >= 1"),
    "truncated.satdem": (signed(body())[:150], "truncated"),
    "truncated_in_checksum.satdem": (signed(body())[:-5], "truncated"),
    "no_spheres.satdem": (signed(body(lines=[])), "the sample has no spheres"),
    "three_numbers.satdem": (signed(body(lines=["0.01 0.01 0.003"])), "a sphere line needs 4 numbers"),
    "word_for_number.satdem": (signed(body(lines=["0.01 0.01 0.01 big"])), "'big' is not a number"),
    "empty.satdem": (b"", "the file is empty"),
    "missing_header_key.satdem": (signed(body().replace("seed 1\n", "")), "expected header key"),
    "huge_count.satdem": (signed(body(spheres=99999999999999)), "declares 99999999999999 spheres"),
    "binary.satdem": (bytes(range(256)), "not a satdem sample file"),
}

with open(os.path.join(HERE, "expected.txt"), "w") as index:
    index.write("# file | message substring (tests/checkpoint/test_bad_inputs.cpp reads this)\n")
    for name, (data, message) in sorted(CASES.items()):
        with open(os.path.join(HERE, name), "wb") as f:
            f.write(data)
        index.write(f"{name} | {message}\n")
