"""NumPy's side of tests/test_npy_dict.cpp.

usage: npy_dict_check.py DIR

DIR/spec.json lists the dict files the C++ test wrote: for each, its entries (name, dtype,
shape), filled with the formula below. For every case this script
  * loads the C++ file with np.load(allow_pickle=True).item() and checks keys (in order),
    dtypes, shapes and values;
  * builds the same dict itself, saves it with np.save and checks that the C++ file is
    byte-for-byte identical to NumPy's.
It also writes DIR/numpy/*.pkl.npy, files NumPy made (other pickle protocols, hostile
contents) for the C++ reader, described in DIR/numpy/spec.json.
Exit status 0 only if every check passed; failures are printed.
"""
import json
import os
import pickle
import sys

import numpy as np


def formula(dtype, n):
    i = np.arange(n, dtype=np.int64)
    if dtype == "f4":
        return (i.astype(np.float64) * 0.25 - 3.0).astype(np.float32)
    if dtype == "f8":
        return i.astype(np.float64) * 0.37 - 5.0
    if dtype == "i4":
        return (i * 7919 - 1000).astype(np.int32)
    if dtype == "i8":
        return i * 3000000007 - 5
    if dtype == "u1":
        return ((i * 37) % 256).astype(np.uint8)
    raise ValueError(dtype)


def build(entries):
    d = {}
    for e in entries:
        n = int(np.prod(e["shape"], dtype=np.int64))
        d[e["name"]] = formula(e["dtype"], n).reshape(e["shape"])
    return d


def npy_header_and_pickle(obj, protocol):
    """What np.save writes for a dict, but with any pickle protocol."""
    arr = np.empty((), dtype=object)
    arr[()] = obj
    header = {"descr": "|O", "fortran_order": False, "shape": ()}
    import io

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, header)
    return buf.getvalue() + pickle.dumps(arr, protocol=protocol)


def main():
    out = sys.argv[1]
    spec = json.load(open(os.path.join(out, "spec.json")))
    failures = []
    for case in spec:
        path = os.path.join(out, case["file"])
        want = build(case["entries"])
        try:
            got = np.load(path, allow_pickle=True).item()
        except Exception as e:  # noqa: BLE001 - report any loader failure
            failures.append(f"{case['file']}: np.load failed: {e!r}")
            continue
        if list(got.keys()) != list(want.keys()):
            failures.append(f"{case['file']}: keys {list(got)} != {list(want)}")
            continue
        for k in want:
            g, w = got[k], want[k]
            if g.dtype != w.dtype or g.shape != w.shape or not np.array_equal(g, w):
                failures.append(f"{case['file']}: '{k}' {g.dtype}{g.shape} != {w.dtype}{w.shape}")
        mine = os.path.join(out, "numpy_" + case["file"])  # ends in .npy: np.save keeps it
        np.save(mine, want)
        a = open(path, "rb").read()
        b = open(mine, "rb").read()
        if a != b:
            first = next((i for i in range(min(len(a), len(b))) if a[i] != b[i]), min(len(a), len(b)))
            failures.append(
                f"{case['file']}: {len(a)} bytes differ from NumPy's {len(b)} bytes at byte {first}"
            )

    # Files for the C++ reader.
    nd = os.path.join(out, "numpy")
    os.makedirs(nd, exist_ok=True)
    ref = {
        "virtual_points": formula("f4", 2 * 14).reshape(2, 14),
        "real_points": formula("f4", 3 * 15).reshape(3, 15),
        "real_points_indice": formula("i8", 3),
    }
    readable = []
    for protocol in (3, 4):
        name = f"protocol{protocol}.pkl.npy"
        open(os.path.join(nd, name), "wb").write(npy_header_and_pickle(ref, protocol))
        readable.append(name)
    # The reference's empty case: np.zeros defaults to float64.
    np.save(os.path.join(nd, "reference_empty.pkl.npy"),
            {"virtual_points": np.zeros([0, 14]), "real_points": np.zeros([0, 15]),
             "real_points_indice": np.zeros(0)})
    readable.append("reference_empty.pkl.npy")
    hostile = {
        "protocol2.pkl.npy": npy_header_and_pickle(ref, 2),
        "protocol5.pkl.npy": npy_header_and_pickle(ref, 5),
        "big_endian.pkl.npy": npy_header_and_pickle({"a": np.arange(3, dtype=">f4")}, 3),
        "fortran.pkl.npy": npy_header_and_pickle({"a": np.asfortranarray(np.ones((2, 3), np.float32))}, 3),
        "not_a_dict.pkl.npy": npy_header_and_pickle([1, 2], 3),
        "int_key.pkl.npy": npy_header_and_pickle({1: np.ones(2, np.float32)}, 3),
        "string_value.pkl.npy": npy_header_and_pickle({"a": "text"}, 3),
        "structured.pkl.npy": npy_header_and_pickle({"a": np.zeros(2, dtype=[("x", "f4")])}, 3),
        "float16.pkl.npy": npy_header_and_pickle({"a": np.zeros(2, dtype=np.float16)}, 3),
        "os_system.pkl.npy": npy_header_and_pickle(os.system, 3),
    }
    for name, data in hostile.items():
        open(os.path.join(nd, name), "wb").write(data)
    json.dump({"readable": readable, "hostile": sorted(hostile)}, open(os.path.join(nd, "spec.json"), "w"))

    for f in failures:
        print("FAIL:", f)
    print(f"{len(spec)} cases checked against NumPy {np.__version__}, {len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
