"""LZF decompression (liblzf's format), as PCD ``binary_compressed`` files use it.

Pure Python: the loop runs once per LZF token, and literal runs and non-overlapping back
references are copied as slices, so a VGA PCD file decompresses in a fraction of a second.
"""

from __future__ import annotations


class LzfError(ValueError):
    """The data is not a valid LZF stream of the announced size."""


def lzf_decompress(data: bytes | bytearray | memoryview, size: int) -> bytes:
    """Decompresses one LZF block.

    Args:
        data: the compressed bytes.
        size: the exact uncompressed size in bytes.

    Returns:
        ``size`` bytes.

    Raises:
        LzfError: the stream is truncated, refers before its start, or does not decode to
            exactly ``size`` bytes.
    """
    src = bytes(data)
    out = bytearray(size)
    ip = op = 0
    n = len(src)
    while ip < n:
        ctrl = src[ip]
        ip += 1
        if ctrl < 32:  # literal run of ctrl + 1 bytes
            length = ctrl + 1
            if ip + length > n or op + length > size:
                raise LzfError("LZF literal run overflows the input or the output")
            out[op:op + length] = src[ip:ip + length]
            ip += length
            op += length
            continue
        length = ctrl >> 5
        if length == 7:
            if ip >= n:
                raise LzfError("LZF stream truncated in a back reference")
            length += src[ip]
            ip += 1
        if ip >= n:
            raise LzfError("LZF stream truncated in a back reference")
        ref = op - ((ctrl & 0x1F) << 8) - src[ip] - 1
        ip += 1
        length += 2
        if ref < 0 or op + length > size:
            raise LzfError("LZF back reference points outside the output")
        if ref + length <= op:
            out[op:op + length] = out[ref:ref + length]
        else:  # overlapping: the run repeats the last (op - ref) bytes
            period = op - ref
            chunk = bytes(out[ref:op])
            reps = length // period + 1
            out[op:op + length] = (chunk * reps)[:length]
        op += length
    if op != size:
        raise LzfError(f"LZF stream decoded to {op} bytes, {size} expected")
    return bytes(out)


def lzf_compress_literal(data: bytes) -> bytes:
    """A valid LZF stream that stores ``data`` as literal runs only (no compression).

    Used to write ``binary_compressed`` PCD files that any LZF reader accepts.
    """
    out = bytearray()
    for start in range(0, len(data), 32):
        chunk = data[start:start + 32]
        out.append(len(chunk) - 1)
        out += chunk
    return bytes(out)
