"""A small reader for the single-band TIFFs dimkit writes (GDAL GTiff): 8-bit or float32, strips
or tiles, no compression or DEFLATE, horizontal predictor or none. Debian's python3-numpy is
the only dependency (no GDAL bindings or PIL are assumed).

    from tiff import read_tiff
    a = read_tiff("pairs/scene/v01-v02/t000/disparity.tif")   # numpy array, H x W
"""
import struct
import zlib

import numpy as np

_TYPES = {1: 1, 2: 1, 3: 2, 4: 4, 5: 8, 6: 1, 7: 1, 8: 2, 9: 4, 10: 8, 11: 4, 12: 8, 16: 8}


class TiffError(ValueError):
    pass


def _tags(data, path):
    if data[:2] == b"II":
        e = "<"
    elif data[:2] == b"MM":
        e = ">"
    else:
        raise TiffError(f"{path}: not a TIFF file (no II/MM byte-order mark)")
    magic, = struct.unpack(e + "H", data[2:4])
    if magic == 43:
        raise TiffError(f"{path}: BigTIFF is not supported by this reader")
    if magic != 42:
        raise TiffError(f"{path}: not a TIFF file (magic {magic}, expected 42)")
    ifd, = struct.unpack(e + "I", data[4:8])
    if ifd + 2 > len(data):
        raise TiffError(f"{path}: truncated (first directory at {ifd}, file is {len(data)} bytes)")
    n, = struct.unpack(e + "H", data[ifd:ifd + 2])
    tags = {}
    for k in range(n):
        off = ifd + 2 + 12 * k
        tag, typ, count = struct.unpack(e + "HHI", data[off:off + 8])
        size = _TYPES.get(typ, 1) * count
        raw = data[off + 8:off + 12] if size <= 4 else data[struct.unpack(e + "I", data[off + 8:off + 12])[0]:][:size]
        fmt = {1: "B", 2: "s", 3: "H", 4: "I", 6: "b", 8: "h", 9: "i", 11: "f", 12: "d", 16: "Q"}.get(typ)
        if fmt is None or fmt == "s":
            tags[tag] = raw
            continue
        tags[tag] = list(struct.unpack(e + fmt * count, raw[:struct.calcsize(fmt) * count]))
    return e, tags


def read_tiff(path):
    with open(path, "rb") as f:
        data = f.read()
    e, t = _tags(data, path)
    width, height = t[256][0], t[257][0]
    bits = t.get(258, [1])[0]
    fmt = t.get(339, [1])[0]  # 1 uint, 2 int, 3 float
    spp = t.get(277, [1])[0]
    comp = t.get(259, [1])[0]
    predictor = t.get(317, [1])[0]
    if spp != 1:
        raise TiffError(f"{path}: {spp} samples per pixel; this reader takes single-band rasters")
    dtype = {(8, 1): "u1", (16, 1): "u2", (32, 3): "f4", (32, 1): "u4", (16, 2): "i2", (32, 2): "i4", (64, 3): "f8"}.get((bits, fmt))
    if dtype is None:
        raise TiffError(f"{path}: {bits}-bit samples of format {fmt} are not supported")
    dt = np.dtype(e + dtype)
    if comp not in (1, 8, 32946):
        raise TiffError(f"{path}: compression {comp} is not supported (expected none or DEFLATE)")

    def decode(chunk, w, h):
        raw = zlib.decompress(chunk) if comp != 1 else chunk
        if predictor == 3:
            # Floating-point predictor (Adobe TN3): per row, the bytes are split into planes,
            # most significant first, and differenced along the row as bytes.
            b = np.frombuffer(raw, dtype=np.uint8, count=w * h * dt.itemsize).reshape(h, dt.itemsize * w)
            b = np.cumsum(b, axis=1, dtype=np.uint8).reshape(h, dt.itemsize, w).transpose(0, 2, 1)
            return np.ascontiguousarray(b[:, :, ::-1]).view(np.dtype("<" + dtype)).reshape(h, w).copy()
        a = np.frombuffer(raw, dtype=dt, count=w * h).reshape(h, w).copy()
        if predictor == 2:
            a = np.cumsum(a, axis=1, dtype=a.dtype)
        return a

    out = np.zeros((height, width), dtype=dt.newbyteorder("="))
    if 322 in t:  # tiles
        tw, th = t[322][0], t[323][0]
        offsets, counts = t[324], t[325]
        across = (width + tw - 1) // tw
        for i, (o, c) in enumerate(zip(offsets, counts)):
            ty, tx = divmod(i, across)
            tile = decode(data[o:o + c], tw, th)
            h = min(th, height - ty * th)
            w = min(tw, width - tx * tw)
            out[ty * th:ty * th + h, tx * tw:tx * tw + w] = tile[:h, :w]
    else:
        rows = t.get(278, [height])[0]
        for i, (o, c) in enumerate(zip(t[273], t[279])):
            h = min(rows, height - i * rows)
            out[i * rows:i * rows + h] = decode(data[o:o + c], width, h)
    return out
