#!/usr/bin/python3
"""Cross-checks mvp's .npy writer and reader against NumPy itself (run by tests/test_npy.cpp).

Usage: npy_reader_check.py DIR EXPECTED_CPP_FILES

1. Every DIR/cpp_<descr>_<shape>.npy (written by mvp::io::write_npy) must load with np.load to
   the expected dtype, shape and values, and must be byte-identical to what np.save writes for
   the same array (NumPy >= 1.24, whose header layout mvp reproduces). Exactly
   EXPECTED_CPP_FILES such files must be present.
2. Writes DIR/py_<descr>_<shape>_v<major>.npy with np.save / numpy.lib.format.write_array
   (format versions 1.0, 2.0, 3.0) for the C++ reader to check.

Names: <descr> is f4 f8 i4 i8 u1; <shape> is 'scalar' or dims joined by 'x' ('0x14', '7').
Values are a function of the flat C-order index i, the same formula as in test_npy.cpp:
  f4: float32(i * 0.37 - 5)   f8: i * 0.37 - 5   i4: i * 7919 - 1000
  i8: i * 3000000007 - 5      u1: (i * 37) % 256
Exits non-zero with a message on the first mismatch.
"""
import io
import os
import sys

import numpy as np
import numpy.lib.format as npformat

DTYPES = {"f4": np.float32, "f8": np.float64, "i4": np.int32, "i8": np.int64, "u1": np.uint8}


def expected(descr, shape):
    n = int(np.prod(shape, dtype=np.int64)) if shape else 1
    i = np.arange(n, dtype=np.int64)
    if descr == "f4":
        v = (i * 0.37 - 5).astype(np.float32)
    elif descr == "f8":
        v = i * 0.37 - 5
    elif descr == "i4":
        v = (i * 7919 - 1000).astype(np.int32)
    elif descr == "i8":
        v = i * 3000000007 - 5
    else:
        v = ((i * 37) % 256).astype(np.uint8)
    return v.astype(DTYPES[descr]).reshape(shape)


def parse_shape(text):
    return () if text == "scalar" else tuple(int(d) for d in text.split("x"))


def shape_name(shape):
    return "scalar" if shape == () else "x".join(str(d) for d in shape)


def fail(msg):
    print("npy_reader_check: FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


def check_cpp_files(directory, expected_count):
    byte_exact = hasattr(npformat, "GROWTH_AXIS_MAX_DIGITS")  # the header layout of NumPy >= 1.24
    names = sorted(f for f in os.listdir(directory) if f.startswith("cpp_") and f.endswith(".npy"))
    if len(names) != expected_count:
        fail("found %d cpp_*.npy files in %s, expected %d" % (len(names), directory, expected_count))
    for name in names:
        descr, shape_text = name[len("cpp_"):-len(".npy")].split("_")
        want = expected(descr, parse_shape(shape_text))
        path = os.path.join(directory, name)
        got = np.load(path, allow_pickle=False)
        if got.dtype != want.dtype:
            fail("%s: dtype %s, expected %s" % (name, got.dtype, want.dtype))
        if got.shape != want.shape:
            fail("%s: shape %s, expected %s" % (name, got.shape, want.shape))
        if not np.array_equal(got, want):
            fail("%s: values differ from the formula" % name)
        if byte_exact:
            buf = io.BytesIO()
            np.save(buf, want)
            with open(path, "rb") as f:
                mine = f.read()
            if mine != buf.getvalue():
                fail("%s: bytes differ from np.save (first 128: %r vs %r)"
                     % (name, mine[:128], buf.getvalue()[:128]))
    print("npy_reader_check: %d C++ files load in NumPy %s%s" %
          (len(names), np.__version__, " and match np.save byte for byte" if byte_exact else ""))


def write_py_files(directory):
    shapes = [(), (0,), (7,), (0, 14), (3, 14), (2, 3, 4)]
    cases = [(d, s, (1, 0)) for d in DTYPES for s in shapes]
    cases += [("f4", (3, 14), (2, 0)), ("f4", (3, 14), (3, 0)), ("u1", (7,), (2, 0))]
    for descr, shape, version in cases:
        name = "py_%s_%s_v%d.npy" % (descr, shape_name(shape), version[0])
        with open(os.path.join(directory, name), "wb") as f:
            if version == (1, 0):
                np.save(f, expected(descr, shape))
            else:
                npformat.write_array(f, expected(descr, shape), version=version)
    print("npy_reader_check: wrote %d NumPy files" % len(cases))


def main():
    if len(sys.argv) != 3:
        fail("usage: npy_reader_check.py DIR EXPECTED_CPP_FILES")
    check_cpp_files(sys.argv[1], int(sys.argv[2]))
    write_py_files(sys.argv[1])


if __name__ == "__main__":
    main()
