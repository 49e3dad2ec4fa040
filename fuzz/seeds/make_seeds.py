#!/usr/bin/env python3
"""Writes small seed inputs for kernel_file and lae_file (the documented formats, CRC-32 as zlib).

Usage (from fuzz/): python3 seeds/make_seeds.py  -> corpus/kernel_file/, corpus/lae_file/
"""
import math, os, random, struct, zlib

def q15(v):
    x = round(struct.unpack('<f', struct.pack('<f', v))[0] * 32768.0)
    return max(-32768, min(32767, x))

def kernel(k, separable, taps_of):
    r = (k - 1) // 2
    n = k if separable else k * k
    h = b'RPHK' + struct.pack('<HBBB3x', 1, k, 2, 1 if separable else 0)
    h += struct.pack('<dddd', 0.25e-3, 520e-9, 10.8e-6, 0.8) + struct.pack('<H2x', n)
    taps = []
    for t in range(n):
        if separable:
            taps.append(taps_of(abs(t - r), 0))
        else:
            a, b = abs(t % k - r), abs(t // k - r)
            taps.append(taps_of(max(a, b), min(a, b)))
    body = h + b''.join(struct.pack('<ff', re, im) for re, im in taps)
    body += b''.join(struct.pack('<hh', q15(re), q15(im)) for re, im in taps)
    return body + struct.pack('<I', zlib.crc32(body))

def lae(storage, dims, fill):
    layers, frames, colours, w, h, tw, th = dims
    hdr = b'RLAE' + struct.pack('<HBB', 1, storage, 0) + struct.pack('<7I', *dims) + b'\0' * 4
    ta, td = -(-w // tw), -(-h // th)
    rec = []
    for i in range(layers * frames * colours * ta * td):
        codes = bytes(fill(i, j) for j in range(2 * tw * th * storage))
        rec.append(struct.pack('<ff', 0.01 * (i % 3), 0.5) + codes)
    body = hdr + b''.join(rec)
    return body + struct.pack('<I', zlib.crc32(body))

os.makedirs('corpus/kernel_file', exist_ok=True)
os.makedirs('corpus/lae_file', exist_ok=True)
rnd = random.Random(1)
for k in (3, 9, 13):
    for sep in (True, False):
        kb = kernel(k, sep, lambda p, q: (math.cos(p + q) / (1 + p * q), math.sin(p - q) / 4))
        open(f'corpus/kernel_file/k{k}{"s" if sep else "2"}', 'wb').write(b'\0' + kb)
for n, (st, dims) in enumerate([(1, (1, 1, 1, 8, 4, 4, 4)), (2, (2, 1, 3, 5, 7, 2, 3)), (1, (1, 2, 1, 16, 16, 16, 16))]):
    f = lae(st, dims, lambda i, j: rnd.randrange(256))
    query = bytes(rnd.randrange(256) for _ in range(64))
    open(f'corpus/lae_file/seed{n}', 'wb').write(b'\0' + struct.pack('<H', len(f)) + f + query)
