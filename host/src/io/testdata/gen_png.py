# Generates tiny PNG test vectors with Python's zlib/struct only (independent of the png crate).
# Run: python3 gen_png.py. Pixel values are listed in the Rust tests (io/image/tests.rs).
import struct, zlib

def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)

def png(name, w, h, depth, ctype, rows, extra=b""):
    raw = b"".join(b"\x00" + r for r in rows)  # filter type 0 on every row
    ihdr = struct.pack(">IIBBBBB", w, h, depth, ctype, 0, 0, 0)
    with open(name, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + extra + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))

# 2 x 1 grey 16-bit: 0, 65535
png("grey16_2x1.png", 2, 1, 16, 0, [struct.pack(">HH", 0, 65535)])
# 2 x 1 grey+alpha 8-bit: (51, 255), (255, 0)
png("greya8_2x1.png", 2, 1, 8, 4, [bytes([51, 255, 255, 0])])
# 1 x 2 RGB 8-bit: (255, 0, 0), (0, 128, 255)
png("rgb8_1x2.png", 1, 2, 8, 2, [bytes([255, 0, 0]), bytes([0, 128, 255])])
# 2 x 1 RGBA 16-bit: (65535, 0, 32768, 65535), (1, 2, 3, 0)
png("rgba16_2x1.png", 2, 1, 16, 6, [struct.pack(">8H", 65535, 0, 32768, 65535, 1, 2, 3, 0)])
# 2 x 1 palette 8-bit with tRNS: entry 0 = (10, 20, 30) alpha 128, entry 1 = (40, 50, 60) opaque
png("pal8_2x1.png", 2, 1, 8, 3, [bytes([1, 0])],
    chunk(b"PLTE", bytes([10, 20, 30, 40, 50, 60])) + chunk(b"tRNS", bytes([128])))
# 3 x 1 grey 8-bit phase levels 0, 64, 255
png("phase8_3x1.png", 3, 1, 8, 0, [bytes([0, 64, 255])])
# 1 x 1 IHDR claiming 30000 x 30000 (a decompression bomb's header; data is one row only)
png("bomb_header.png", 30000, 30000, 8, 0, [bytes(30000)])
