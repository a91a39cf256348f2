#!/usr/bin/env python3
"""Independent .pdeanim (v2.2) decoder written from spec/pdeanim-format.md only.

Usage:
  specdec.py FILE --info            print chunk list / header (JSON)
  specdec.py FILE --t T [-o x.obj]  positions at time T
  specdec.py FILE --pc2 out.pc2     positions at every source frame
"""
import ctypes, struct, math, sys, json, os

# spec-ambiguity variants for experiments (comma-separated in $PDEVAR); default = literal reading
VAR = set(x for x in os.environ.get('PDEVAR', '').split(',') if x)

# ---------------------------------------------------------------- libs
_zstd = ctypes.CDLL("libzstd.so.1")
_zstd.ZSTD_decompress.restype = ctypes.c_size_t
_zstd.ZSTD_decompress.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p, ctypes.c_size_t]
_zstd.ZSTD_getFrameContentSize.restype = ctypes.c_ulonglong
_zstd.ZSTD_getFrameContentSize.argtypes = [ctypes.c_void_p, ctypes.c_size_t]
_zstd.ZSTD_isError.restype = ctypes.c_uint
_zstd.ZSTD_isError.argtypes = [ctypes.c_size_t]
_xxh = ctypes.CDLL("libxxhash.so.0")
_xxh.XXH32.restype = ctypes.c_uint32
_xxh.XXH32.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_uint32]


class DecodeError(Exception):
    def __init__(self, code, msg=""):
        super().__init__(f"{code}: {msg}")
        self.code = code


def xxh32(b):
    buf = ctypes.create_string_buffer(bytes(b), len(b))
    return _xxh.XXH32(buf, len(b), 0)


def zstd_decompress(b, raw):
    src = ctypes.create_string_buffer(bytes(b), len(b))
    fcs = _zstd.ZSTD_getFrameContentSize(src, len(b))
    if fcs != raw:
        raise DecodeError("Corrupt", "zstd frame content size")
    dst = ctypes.create_string_buffer(max(raw, 1))
    r = _zstd.ZSTD_decompress(dst, raw, src, len(b))
    if _zstd.ZSTD_isError(r) or r != raw:
        raise DecodeError("Corrupt", "zstd")
    return dst.raw[:raw]


def f32(x):
    return struct.unpack('<f', struct.pack('<f', x))[0]


def f32bits(x):
    return struct.unpack('<I', struct.pack('<f', x))[0]


def bits2f32(b):
    return struct.unpack('<f', struct.pack('<I', b & 0xffffffff))[0]


def s32(x):
    x &= 0xffffffff
    return x - (1 << 32) if x & 0x80000000 else x


def unzig(z):
    return (z >> 1) ^ -(z & 1)


# ---------------------------------------------------------------- reader
class R:
    def __init__(self, b):
        self.b = b
        self.p = 0

    def need(self, n):
        if self.p + n > len(self.b):
            raise DecodeError("Truncated")

    def u8(self):
        self.need(1); v = self.b[self.p]; self.p += 1; return v

    def i8(self):
        v = self.u8(); return v - 256 if v >= 128 else v

    def u16(self):
        self.need(2); v = struct.unpack_from('<H', self.b, self.p)[0]; self.p += 2; return v

    def u32(self):
        self.need(4); v = struct.unpack_from('<I', self.b, self.p)[0]; self.p += 4; return v

    def u64(self):
        self.need(8); v = struct.unpack_from('<Q', self.b, self.p)[0]; self.p += 8; return v

    def f32(self):
        self.need(4); v = struct.unpack_from('<f', self.b, self.p)[0]; self.p += 4; return v

    def f64(self):
        self.need(8); v = struct.unpack_from('<d', self.b, self.p)[0]; self.p += 8; return v

    def varint(self):
        v = 0
        for i in range(5):
            c = self.u8()
            v |= (c & 0x7f) << (7 * i)
            if not c & 0x80:
                if i >= 1 and c == 0:
                    raise DecodeError("Corrupt", "non-minimal varint")
                if i == 4 and c > 0x0f:
                    raise DecodeError("Corrupt", "varint >= 2^32")
                return v
        raise DecodeError("Corrupt", "varint too long")

    def zvarint(self):
        return unzig(self.varint())

    def rest(self):
        v = self.b[self.p:]; self.p = len(self.b); return v

    def end(self):
        if self.p != len(self.b):
            raise DecodeError("Corrupt", "bytes left over in payload")


# ---------------------------------------------------------------- range coder
class Prob:
    __slots__ = ("p", "n")

    def __init__(self):
        self.p = 2048; self.n = 0


class ValueCtx:
    def __init__(self):
        self.nonzero = Prob(); self.sign = Prob()
        self.exp = [Prob() for _ in range(31)]
        self.mant = [[Prob() for _ in range(3)] for _ in range(32)]


class RangeDecoder:
    def __init__(self, data):
        self.d = bytes(data); self.i = 0; self.overrun = False
        self.range = 0xFFFFFFFF
        self.code = 0
        for _ in range(4):
            self.code = (self.code << 8) | self.byte()

    def byte(self):
        if self.i >= len(self.d):
            self.overrun = True; self.i += 1; return 0
        v = self.d[self.i]; self.i += 1; return v

    def norm(self):
        while self.range < (1 << 24):
            self.range = (self.range << 8) & 0xffffffff
            self.code = ((self.code << 8) | self.byte()) & 0xffffffff

    def bit(self, pr):
        bound = (self.range >> 12) * pr.p
        if self.code < bound:
            x = 0; self.range = bound
        else:
            x = 1; self.code -= bound; self.range -= bound
        shift = min(1 + pr.n, 5)
        pr.n = min(pr.n + 1, 255)
        if x == 0:
            pr.p += (4096 - pr.p) >> shift
        else:
            pr.p -= pr.p >> shift
        self.norm()
        return x

    def direct(self):
        self.range >>= 1
        if self.code >= self.range:
            self.code -= self.range; x = 1
        else:
            x = 0
        self.norm()
        return x

    def value(self, ctx):
        if not self.bit(ctx.nonzero):
            return 0
        e = 0
        while e < 31:
            if not self.bit(ctx.exp[e]):
                break
            e += 1
        sign = self.bit(ctx.sign)
        if e == 31 and not sign:
            raise DecodeError("Corrupt", "+2^31")
        m = 1
        if e >= 1:
            f = self.bit(ctx.mant[e][0]); m = 2 * m + f
            if e >= 2:
                s = self.bit(ctx.mant[e][1 + f]); m = 2 * m + s
                for _ in range(e - 2):
                    m = 2 * m + self.direct()
        return -m if sign else m

    def finish(self):
        if self.overrun or self.i != len(self.d) or not self.code < self.range:
            raise DecodeError("Corrupt", f"range stream end: read {self.i} of {len(self.d)}, code<range={self.code < self.range}")


def _load_freq(name, contexts):
    # spec/<name> (§8.15, §8.11): rows of 16 frequencies, each >= 1, summing to 4096
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'spec', name)
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line.startswith('{'):
                rows.append([int(x) for x in line.strip('{},').split(',')])
    assert len(rows) == contexts and all(len(r) == 16 and sum(r) == 4096 and min(r) >= 1 for r in rows)
    return rows


Q_FREQ = _load_freq('q_class_frequencies.inc', 512)
M_FREQ = _load_freq('motion_class_frequencies.inc', 800)


class RansReader:
    """§8.15 Rans_Size, Rans_Words, Q_Raw: values by class symbol, raw bits."""

    def __init__(self, data):
        r = R(data)
        rsize = r.varint()
        if rsize < 4 or rsize % 2 or rsize > len(data) - r.p:
            raise DecodeError("Corrupt", "Rans_Size")
        self.words = data[r.p:r.p + rsize]
        self.rawb = data[r.p + rsize:]
        self.x = struct.unpack_from('<I', self.words, 0)[0]
        if self.x < 1 << 16:
            raise DecodeError("Corrupt", "rANS initial state")
        self.wi = 4
        self.bitpos = 0

    def raw(self, n):
        v = 0
        for _ in range(n):
            i = self.bitpos
            if i >= 8 * len(self.rawb):
                raise DecodeError("Corrupt", "raw bits end")
            v = (v << 1) | ((self.rawb[i >> 3] >> (7 - (i & 7))) & 1)
            self.bitpos += 1
        return v

    def value(self, f):
        slot = self.x & 4095
        sym, start = 0, 0
        while start + f[sym] <= slot:
            start += f[sym]; sym += 1
        self.x = f[sym] * (self.x >> 12) + slot - start
        if self.x < 1 << 16:
            if self.wi + 2 > len(self.words):
                raise DecodeError("Corrupt", "rANS words end")
            self.x = (self.x << 16) | struct.unpack_from('<H', self.words, self.wi)[0]; self.wi += 2
        cl = sym + (self.raw(5) if sym == 15 else 0)
        if cl > 32:
            raise DecodeError("Corrupt", "class")
        if not cl:
            return 0
        neg = self.raw(1)
        mag = (1 << (cl - 1)) | self.raw(cl - 1)
        if neg == 0 and mag == 1 << 31:
            raise DecodeError("Corrupt", "+2^31")
        return -mag if neg else mag

    def finish(self):
        if self.wi != len(self.words) or self.x != 1 << 16:
            raise DecodeError("Corrupt", "rANS end")
        b = self.bitpos
        if (b + 7) // 8 != len(self.rawb) or (b % 8 and self.rawb[-1] & ((1 << (8 - b % 8)) - 1)):
            raise DecodeError("Corrupt", "raw bits end")


def mclass(v):
    if v == 0:
        return 0
    return 1 + (abs(v).bit_length() - 1)


# ---------------------------------------------------------------- constants
POLY01, EXP, TRIG, POLY23, HSTART, HEND, HCONT, HJUMP, VSTART, VKNOT, VCONT = range(11)
HAS_M = {EXP, TRIG, HEND, VKNOT}
NO_COEF = {HCONT, VCONT}
HERM = {HSTART, HEND, HCONT, HJUMP}
VALK = {VSTART, VKNOT, VCONT}
J4 = {VSTART, VKNOT}


def J_of(k):
    return 4 if k in J4 else 8


# ---------------------------------------------------------------- meshopt
def meshopt_decode(buf, T):
    if len(buf) < 1 + T + 16:
        raise DecodeError("Truncated", "meshopt")
    if buf[0] != 0xe1:
        raise DecodeError("Corrupt", "meshopt header")
    ef = [[0xFFFFFFFF, 0xFFFFFFFF] for _ in range(16)]
    vf = [0xFFFFFFFF] * 16
    eo = 0; vo = 0; nxt = 0; last = 0
    code = 1; data = 1 + T; end = len(buf) - 16; aux = buf[end:]
    M = 0xFFFFFFFF
    out = []

    def dindex(data, last):
        v = buf[data]; data += 1
        if v >= 128:
            v &= 127; shift = 7
            for _ in range(4):
                g = buf[data]; data += 1
                v |= (g & 127) << shift; shift += 7
                if g < 128:
                    break
        v &= M
        d = (v >> 1) ^ (-(v & 1) & M)
        return data, (last + d) & M

    for _ in range(T):
        if data > end:
            raise DecodeError("Corrupt", "meshopt data")
        ct = buf[code]; code += 1
        if ct < 0xf0:
            fe = ct >> 4
            a, b = ef[(eo - 1 - fe) & 15]
            fec = ct & 15
            if fec < 13:
                cf = vf[(vo - 1 - fec) & 15]
                c = nxt if fec == 0 else cf
                f0 = 1 if fec == 0 else 0
                nxt = (nxt + f0) & M
                out.append((a, b, c))
                vf[vo] = c; vo = (vo + f0) & 15
            else:
                if fec != 15:
                    c = (last + (fec - (fec ^ 3))) & M
                else:
                    data, c = dindex(data, last)
                last = c
                out.append((a, b, c))
                vf[vo] = c; vo = (vo + 1) & 15
            ef[eo] = [c, b]; eo = (eo + 1) & 15
            ef[eo] = [a, c]; eo = (eo + 1) & 15
        else:
            if ct < 0xfe:
                ca = aux[ct & 15]
                feb = ca >> 4; fec = ca & 15
                a = nxt; nxt = (nxt + 1) & M
                bf = vf[(vo - feb) & 15]
                b = nxt if feb == 0 else bf
                feb0 = 1 if feb == 0 else 0
                nxt = (nxt + feb0) & M
                cf = vf[(vo - fec) & 15]
                c = nxt if fec == 0 else cf
                fec0 = 1 if fec == 0 else 0
                nxt = (nxt + fec0) & M
                out.append((a, b, c))
                vf[vo] = a; vo = (vo + 1) & 15
                vf[vo] = b; vo = (vo + feb0) & 15
                vf[vo] = c; vo = (vo + fec0) & 15
            else:
                ca = buf[data]; data += 1
                fea = 0 if ct == 0xfe else 15
                feb = ca >> 4; fec = ca & 15
                if ca == 0:
                    nxt = 0
                if fea == 0:
                    a = nxt; nxt = (nxt + 1) & M
                else:
                    a = 0
                if feb == 0:
                    b = nxt; nxt = (nxt + 1) & M
                else:
                    b = vf[(vo - feb) & 15]
                if fec == 0:
                    c = nxt; nxt = (nxt + 1) & M
                else:
                    c = vf[(vo - fec) & 15]
                if fea == 15:
                    data, a = dindex(data, last); last = a
                if feb == 15:
                    data, b = dindex(data, last); last = b
                if fec == 15:
                    data, c = dindex(data, last); last = c
                out.append((a, b, c))
                vf[vo] = a; vo = (vo + 1) & 15
                vf[vo] = b; vo = (vo + (1 if feb in (0, 15) else 0)) & 15
                vf[vo] = c; vo = (vo + (1 if fec in (0, 15) else 0)) & 15
            ef[eo] = [b, a]; eo = (eo + 1) & 15
            ef[eo] = [c, b]; eo = (eo + 1) & 15
            ef[eo] = [a, c]; eo = (eo + 1) & 15
    if data != end:
        raise DecodeError("Corrupt", "meshopt data not consumed exactly")
    return out


# ---------------------------------------------------------------- file
class Seg:
    pass


class File:
    def __init__(self, data):
        self.data = data
        self.chunks = []
        self.cuts = []  # §8.14 (2.3)
        self.parse()

    # ---- container
    def parse(self):
        d = self.data
        magic = b'\x89PDA\r\n\x1a\n'
        if d[:8] != magic[:min(8, len(d))]:
            raise DecodeError("BadMagic")
        if len(d) < 16:
            raise DecodeError("Truncated")
        self.vmaj, self.vmin, res = struct.unpack_from('<HHI', d, 8)
        if not ((self.vmaj == 2 and self.vmin <= 4) or (self.vmaj, self.vmin) == (1, 0)):
            raise DecodeError("UnsupportedVersion", f"{self.vmaj}.{self.vmin}; reads 1.0, 2.0-2.4")
        if res:
            raise DecodeError("ReservedBitSet")
        self.segs = []
        p = 16
        while True:
            if len(d) - p < 16:
                raise DecodeError("Truncated", "chunk header")
            typ = d[p:p + 4].decode('latin1')
            if not all(('A' <= ch <= 'Z') or ('a' <= ch <= 'z') for ch in typ):
                raise DecodeError("Corrupt", "chunk type not four letters")
            flags, stored, raw = struct.unpack_from('<III', d, p + 4)
            if flags & ~1:
                raise DecodeError("ReservedBitSet", "chunk flags")
            if not flags & 1 and stored != raw:
                raise DecodeError("Corrupt", "stored != raw")
            if flags & 1 and raw > 1024 * stored:  # the inflate limit, spec §6
                raise DecodeError("Corrupt", "raw size beyond 1024 x stored size")
            if p + 20 + stored > len(d):
                raise DecodeError("Truncated", "chunk extent")
            ck = struct.unpack_from('<I', d, p + 16 + stored)[0]
            if xxh32(d[p:p + 16 + stored]) != ck:
                raise DecodeError("ChecksumMismatch", typ)
            pay = d[p + 16:p + 16 + stored]
            known = ('HEAD', 'TOPO', 'CRVS', 'PARM', 'DETL', 'PART', 'MOTN', 'CUTS', 'meta', 'SEGM', 'SEGG', 'SEGR', 'SEGQ', 'CORR',
                     'SEEK')
            if flags & 1 and typ[0].islower() and typ not in known:
                pay = b''  # an unknown skippable chunk is skipped, never decompressed (spec §4)
            elif flags & 1:
                pay = zstd_decompress(pay, raw)
            self.chunks.append(dict(type=typ, offset=p, stored_size=stored, raw_size=raw, compressed=bool(flags & 1)))
            self.chunk(typ, pay, p, 20 + stored)
            p += 20 + stored
            if typ == 'SEEK':
                break
        if len(d) - p < 24:
            raise DecodeError("Truncated", "footer")
        so, ss, fck = struct.unpack_from('<QII', d, p)
        if d[p + 16:p + 24] != b'\x89PDAEND\n':
            raise DecodeError("Corrupt", "footer magic")
        if xxh32(d[p:p + 12]) != fck:
            raise DecodeError("ChecksumMismatch", "footer")
        if so != self.seek_off or ss != self.seek_size or p + 24 != len(d):
            raise DecodeError("Corrupt", "footer")

    def chunk(self, typ, pay, off, size):
        r = R(pay)
        fn = getattr(self, 'c_' + typ, None)
        if fn is None:
            if ord(typ[0]) & 0x20:
                return
            raise DecodeError("UnknownCriticalChunk", typ)
        fn(r, off, size)
        r.end()

    # ---- HEAD
    def c_HEAD(self, r, off, size):
        self.flags = r.u32()
        allowed = 15 if (self.vmaj, self.vmin) >= (2, 3) else 7 if (self.vmaj, self.vmin) >= (2, 2) else (1 if self.vmaj == 2 else 0)
        if self.flags & ~allowed:
            raise DecodeError("ReservedBitSet", "Header_Flags")
        if self.flags & 4 and not self.flags & 1:
            raise DecodeError("Corrupt", "bit 2 without bit 0")
        self.V = r.u32(); self.T = r.u32(); self.C = r.u32(); self.S = r.u32(); self.F = r.u32()
        self.fps = r.f64(); self.t_start = r.f64(); self.t_end = r.f64()
        self.bmin = [r.f32() for _ in range(3)]
        self.bmax = [r.f32() for _ in range(3)]
        self.max_error = r.f32(); self.error_bound = r.f32()
        self.ubits = r.u8(); self.param = r.u8()
        if r.u16():
            raise DecodeError("ReservedBitSet", "HEAD reserved")
        self.parts = None

    # ---- TOPO
    def c_TOPO(self, r, off, size):
        m = r.u8()
        self.topo_method = m
        tris = []
        if m == 0:
            a = 0
            for _ in range(self.T):
                a = (a + unzig(r.varint())) & 0xffffffff
                b = (a + unzig(r.varint())) & 0xffffffff
                c = (a + unzig(r.varint())) & 0xffffffff
                tris.append((a, b, c))
        elif m == 1:
            tris = meshopt_decode(r.rest(), self.T)
        else:
            raise DecodeError("UnsupportedVersion", "Topology_Method")
        for t in tris:
            for x in t:
                if x >= self.V:
                    raise DecodeError("Corrupt", "index")
        self.tris = tris

    # ---- CRVS
    def c_CRVS(self, r, off, size):
        C = self.C
        lens = [r.varint() for _ in range(C)]
        if sum(lens) != self.V or min(lens) < 1:
            raise DecodeError("Corrupt", "chain lengths")
        starts = []
        v = 0
        for _ in range(C):
            v = (v + unzig(r.varint())) & 0xffffffff
            starts.append(v)
        chains = []
        if self.flags & 2:
            nb = [set() for _ in range(self.V)]
            for (a, b, c) in self.tris:
                for x, y in ((a, b), (b, c), (a, c)):
                    if x != y:
                        nb[x].add(y); nb[y].add(x)
            nb = [sorted(s) for s in nb]
            vis = bytearray(self.V)
            for s in starts:
                if s >= self.V or vis[s]:
                    raise DecodeError("Corrupt", "start")
                vis[s] = 1
            for i in range(C):
                ch = [starts[i]]
                u = starts[i]
                for n in range(1, lens[i]):
                    z = r.varint()
                    if z >= 1:
                        cnt = 0; w = None
                        for y in nb[u]:
                            if not vis[y]:
                                if cnt == z - 1:
                                    w = y; break
                                cnt += 1
                        if w is None:
                            raise DecodeError("Corrupt", "rank")
                    else:
                        w = (u + unzig(r.varint())) & 0xffffffff
                        if w >= self.V:
                            raise DecodeError("Corrupt", "w")
                        if not vis[w] and w in nb[u]:
                            raise DecodeError("Corrupt", "unvisited neighbour coded as delta")
                    if vis[w]:
                        raise DecodeError("Corrupt", "visited")
                    vis[w] = 1
                    ch.append(w); u = w
                chains.append(ch)
        else:
            for i in range(C):
                ch = [starts[i]]
                for n in range(1, lens[i]):
                    ch.append((ch[-1] + unzig(r.varint())) & 0xffffffff)
                chains.append(ch)
        seen = bytearray(self.V)
        for ch in chains:
            for x in ch:
                if x >= self.V or seen[x]:
                    raise DecodeError("Corrupt", "not a permutation")
                seen[x] = 1
        self.chains = chains
        bc = [r.varint() for _ in range(3 * C)]
        for b in bc:
            if b < 1:
                raise DecodeError("Corrupt", "basis count")
            if b > 8:
                raise DecodeError("LimitExceeded", "basis count")
        kinds = [[[r.u8() for _ in range(bc[3 * i + a])] for a in range(3)] for i in range(C)]
        Ks = []
        for i in range(C):
            row = []
            for a in range(3):
                ka = []
                for k in kinds[i][a]:
                    if k > 2:
                        raise DecodeError("Corrupt", "space kind")
                    ka.append(0.0)
                row.append(ka)
            Ks.append(row)
        for i in range(C):
            for a in range(3):
                for j, k in enumerate(kinds[i][a]):
                    if k != 0:
                        Ks[i][a][j] = r.f32()
        self.bkinds = kinds; self.bK = Ks

    # ---- PARM
    def c_PARM(self, r, off, size):
        C = self.C
        self.pkinds = [r.u8() for _ in range(C)]
        den = float((1 << self.ubits) - 1)
        self.u = []  # per curve: [ux list, uy, uz]
        for i in range(C):
            N = len(self.chains[i])
            arrs = []
            for a in range(1 if self.pkinds[i] == 0 else 3):
                uq = 0; arr = []
                for n in range(N):
                    uq = (uq + unzig(r.varint())) & 0xffffffff
                    if uq >= (1 << self.ubits):
                        raise DecodeError("Corrupt", "uq")
                    arr.append(uq / den)
                arrs.append(arr)
            if len(arrs) == 1:
                arrs = arrs * 3
            self.u.append(arrs)

    # ---- DETL
    def c_DETL(self, r, off, size):
        C = self.C
        fl = [r.u8() for _ in range(C)]
        exps = {}
        for i in range(C):
            if fl[i] == 1:
                exps[i] = r.i8()
            elif fl[i] != 0:
                raise DecodeError("Corrupt", "offset flag")
        self.offsets = []
        for i in range(C):
            N = len(self.chains[i])
            if fl[i]:
                sc = 2.0 ** exps[i]
                self.offsets.append([[r.zvarint() * sc for _ in range(N)] for a in range(3)])
            else:
                self.offsets.append(None)

    # ---- PART
    def c_PART(self, r, off, size):
        P = r.u32()
        self.P = P
        self.pivots = [(r.f32(), r.f32(), r.f32()) for _ in range(P)]
        vp = [0] * self.V
        if self.flags & 4:
            prev = 0
            for ch in self.chains:
                for v in ch:
                    z = r.varint()
                    if z >= 1:
                        if z - 1 == prev:
                            raise DecodeError("Corrupt", "part repeat")
                        prev = z - 1
                    vp[v] = prev
        else:
            vp = [r.varint() for _ in range(self.V)]
        for x in vp:
            if x >= P:
                raise DecodeError("Corrupt", "part")
        self.vparts = vp

    # ---- MOTN
    def c_MOTN(self, r, off, size):
        K = r.u32(); S = r.u32(); eT = r.i8()
        P = self.P
        eR = [r.i8() for _ in range(P)]
        self.K = K; self.kstep = S
        vals = [[None] * 6 for _ in range(P)]  # decoded float knot values
        if r.p < len(r.b) and r.b[r.p] in (3, 4):
            self.motion_coding = r.u8()
            if self.motion_coding == 4 and (self.vmaj, self.vmin) < (2, 4):
                raise DecodeError("Corrupt", "Motion_Coding 4 before 2.4")
            if self.motion_coding == 3:  # Motion_Stream (2.2)
                rd = RangeDecoder(r.rest())
                predctx = [ValueCtx(), ValueCtx()]
                resctx = [ValueCtx() for _ in range(800)]
                predictor = lambda kap: rd.value(predctx[kap])
                residual = lambda c: rd.value(resctx[c])
            else:  # Motion_Rans (2.4, §8.11)
                rd = RansReader(r.rest())
                predictor = lambda kap: rd.raw(2)
                residual = lambda c: rd.value(M_FREQ[c])
            dall = [[None] * 6 for _ in range(P)]
            for p in range(P):
                for c in range(6):
                    kap = 0 if c < 3 else 1
                    o = predictor(kap)
                    if not 0 <= o <= 3:
                        raise DecodeError("Corrupt", "motion predictor")
                    ds = []
                    for k in range(K):
                        A = 9 if k == 0 else min(mclass(ds[k - 1]), 8)
                        B = None if c in (0, 3) else min(mclass(dall[p][c - 1][k]), 8)
                        Nn = None if p == 0 else min(mclass(dall[p - 1][c][k]), 8)
                        if B is not None and Nn is not None:
                            D = (B + Nn + 1) // 2
                        elif B is not None:
                            D = B
                        elif Nn is not None:
                            D = Nn
                        else:
                            D = 9
                        ds.append(residual(((kap * 4 + o) * 10 + A) * 10 + D))
                    dall[p][c] = ds
                    vals[p][c] = self._motion_q(o, ds, eR[p] if c < 3 else eT)
            rd.finish()
        else:
            self.motion_coding = 0
            for p in range(P):
                for c in range(6):
                    o = r.u8()
                    if o > 2:
                        raise DecodeError("Corrupt", "predictor")
                    ds = [r.zvarint() for _ in range(K)]
                    vals[p][c] = self._motion_q(o, ds, eR[p] if c < 3 else eT)
        self.knots = vals

    def _motion_q(self, o, ds, e):
        q = []
        for k, d in enumerate(ds):
            if k == 0:
                pi = 0
            elif o == 0:
                pi = 0
            elif o == 1:
                pi = q[k - 1]
            elif k == 1:
                pi = q[0]
            elif o == 2:
                pi = 2 * q[k - 1] - q[k - 2]
            else:
                dd = q[k - 1] - q[k - 2]
                pi = q[k - 1] + (int(dd / 2) if 'mp3_trunc' in VAR else dd // 2)
            q.append(pi + d)
            if abs(q[-1]) > (1 << 24):
                raise DecodeError("Corrupt", "knot value")
        sc = 2.0 ** e
        return [x * sc for x in q]

    # ---- CUTS (2.3, §8.14)
    def c_CUTS(self, r, off, size):
        if (self.vmaj, self.vmin) < (2, 3) or not self.flags & 8:
            raise DecodeError("Corrupt", "CUTS before 2.3 or without Header_Flags bit 3")
        n = r.varint()
        if n > self.F - 1:
            raise DecodeError("Corrupt", "Cut_Count")
        f = 0
        cuts = []
        for i in range(n):
            d = r.varint()
            if i > 0 and d < 1:
                raise DecodeError("Corrupt", "cuts must increase")
            f += d
            if f + 1 >= self.F:
                raise DecodeError("Corrupt", "cut after the last frame")
            cuts.append(f)
        self.cuts = cuts

    def c_meta(self, r, off, size):
        self.meta = bytes(r.rest())

    def c_SEEK(self, r, off, size):
        n = r.u32()
        self.seek = [(r.f64(), r.f64(), r.u64(), r.u32()) for _ in range(n)]
        self.seek_off = off; self.seek_size = size

    # ---- segments
    def _seg_fixed(self, r):
        s = Seg()
        s.t0 = r.f64(); s.t1 = r.f64(); s.fb = r.u32(); s.fe = r.u32()
        s.grid = False
        return s

    def c_SEGM(self, r, off, size):
        s = self._seg_fixed(r)
        C = self.C
        counts = [r.varint() for _ in range(3 * C)]
        nt = sum(counts)
        basis = [r.u8() for _ in range(nt)]
        kinds = [r.u8() for _ in range(nt)]
        for k in kinds:
            if k > 10:
                raise DecodeError("Corrupt", "time kind")
        Ms = [0.0] * nt
        for t in range(nt):
            if kinds[t] in HAS_M:
                Ms[t] = r.f32()
        steps = [0] * nt
        for t in range(nt):
            if kinds[t] not in NO_COEF:
                steps[t] = r.i8()
        terms = self._mkterms(counts, basis, kinds, Ms, steps)
        qb = r.u8()
        self.last_qbytes = qb
        if qb == 5:
            stored = self._qstream(RangeDecoder(r.rest()), terms, True)
        elif qb <= 4:
            Nq = sum(J_of(t['kind']) for t in terms if t['kind'] not in NO_COEF)
            planes = [r.b[r.p + p * Nq:r.p + (p + 1) * Nq] for p in range(qb)]
            r.need(qb * Nq); r.p += qb * Nq
            zs = [0] * Nq
            for p in range(qb):
                for k in range(Nq):
                    zs[k] |= planes[p][k] << (8 * p)
            stored = self._assign(terms, [unzig(z) for z in zs])
        else:
            raise DecodeError("Corrupt", "Q_Bytes")
        self._finish_seg(s, terms, counts)

    def _mkterms(self, counts, basis, kinds, Ms, steps):
        terms = []
        i = 0
        for slot, n in enumerate(counts):
            for j in range(n):
                terms.append(dict(slot=slot, basis=basis[i], kind=kinds[i], M=Ms[i], s=steps[i], q=[0] * 8))
                i += 1
        return terms

    def _coef_layout(self, terms):
        ct = [t for t in terms if t['kind'] not in NO_COEF]
        Q = len(ct)
        c8 = [t for t in ct if J_of(t['kind']) == 8]
        order = []  # list of (term, j)
        for j in range(4):
            for t in ct:
                order.append((t, j))
        for j in range(4, 8):
            for t in c8:
                order.append((t, j))
        return ct, order

    def _assign(self, terms, vals):
        ct, order = self._coef_layout(terms)
        if len(vals) != len(order):
            raise DecodeError("Corrupt", "q count")
        for (t, j), v in zip(order, vals):
            t['q'][j] = v
        return vals

    def _q_order(self, terms):
        """The q values' order (§8.7) and, for each (term, j), a function giving its Q_Context
        from the values decoded before it (kept in each term's 'sv')."""
        ct, order = self._coef_layout(terms)
        # neighbour: previous term with coefficients in same slot
        prevc = {}
        nbr = {}
        for t in ct:
            nbr[id(t)] = prevc.get(t['slot'])
            prevc[t['slot']] = t
        for t in ct:
            t['sv'] = [None] * 8

        def context(t, j):
            A = 7 if j == 0 else min(mclass(t['sv'][j - 1]), 6)
            nb = nbr[id(t)]
            if nb is None:
                B = 7
            else:
                nv = nb['sv'][j] if j < J_of(nb['kind']) else 0
                B = 0 if nv == 0 else min(max(1, mclass(nv) + nb['s'] - t['s']), 6)
            return (j * 8 + A) * 8 + B
        return order, context

    def _qstream(self, rd, terms, finish):
        order, context = self._q_order(terms)
        ctxs = [ValueCtx() for _ in range(512)]
        for (t, j) in order:
            v = rd.value(ctxs[context(t, j)])
            t['sv'][j] = v
            t['q'][j] = v
        if finish:
            rd.finish()

    def _qrans(self, data, terms):
        # §8.15 Q_Rans: the q values in _qstream's order and contexts; the class by static rANS
        order, context = self._q_order(terms)
        rd = RansReader(data)
        for (t, j) in order:
            v = rd.value(Q_FREQ[context(t, j)])
            t['sv'][j] = v
            t['q'][j] = v
        rd.finish()

    def _finish_seg(self, s, terms, counts):
        # undo Q_Prediction
        C = self.C
        for slot in range(3 * C):
            last = {}
            for t in terms:
                if t['slot'] != slot:
                    continue
                k = t['kind']; b = t['basis']
                if k in NO_COEF:
                    last.pop(b, None)
                    continue
                if k in (HSTART, HEND, HJUMP, VSTART, VKNOT):
                    p = last.get(b)
                    if p is not None and ((k in HERM and p['kind'] in HERM) or (k in VALK and p['kind'] in VALK)):
                        sp = p['s']; sc = t['s']
                        for j in range(J_of(k)):
                            qp = s32(p['q'][j])
                            if sp >= sc:
                                sh = sp - sc
                                pr = 0 if sh >= 32 else s32(qp << sh)
                            else:
                                pr = qp >> min(sc - sp, 31)
                            t['q'][j] = s32(t['q'][j] + pr)
                    last[b] = t
        # coefficients
        for t in terms:
            k = t['kind']
            c = [0.0] * 8
            if k not in NO_COEF:
                for j in range(J_of(k)):
                    sh = t['s'] + (2 if (k in HERM and j >= 4) else 0)
                    c[j] = t['q'][j] * 2.0 ** sh
            t['c'] = c
        s.slots = [[] for _ in range(3 * C)]
        for t in terms:
            s.slots[t['slot']].append(t)
        s.nterms = len(terms)
        self.segs.append(s)

    def c_SEGQ(self, r, off, size):
        # §8.15: SEGR's fixed part, counts and fields in a sized range-coded stream, then Q_Rans
        if (self.vmaj, self.vmin) < (2, 4):
            raise DecodeError("Corrupt", "SEGQ before 2.4")
        self.c_SEGR(r, off, size, segq=True)

    def c_SEGR(self, r, off, size, segq=False):
        s = self._seg_fixed(r)
        C = self.C
        budget = len(r.b) - r.p  # the term-count bound: every byte after the fixed part
        if segq:
            fsize = r.varint()
            if fsize > len(r.b) - r.p:
                raise DecodeError("Corrupt", "Field_Size")
            stream = r.b[r.p:r.p + fsize]; r.p += fsize
        else:
            stream = r.rest()
        rd = RangeDecoder(stream)
        ctx = {}

        def cx(name):
            if name not in ctx:
                ctx[name] = ValueCtx()
            return ctx[name]
        counts = []
        total = 0
        for i in range(3 * C):
            a = i % 3
            if i == 0:
                pi = 0
            elif a == 0:
                pi = counts[i - 3]
            else:
                pi = counts[i - 1]
            v = s32(pi + rd.value(cx(('Count', 0 if a == 0 else 1))))
            if v < 0:
                raise DecodeError("Corrupt", "count")
            if v > 1024:
                raise DecodeError("LimitExceeded", "terms")
            total += v
            if total > 64 * budget:
                raise DecodeError("Corrupt", "terms per byte")
            counts.append(v)
        n = s.fe - s.fb
        if n < 0:
            n = 0
        terms = []
        slots = []
        last_M = {EXP: 0, TRIG: 0}
        last_step = 0
        for i in range(3 * C):
            c_, a = divmod(i, 3)
            sl = []
            G = {}
            if 'segr_dprev_chunk' not in VAR or i == 0:
                dprev = 0
            P = PM = PC = None
            for j in range(counts[i]):
                Rf = slots[i - 1][j] if (a >= 1 and len(slots[i - 1]) > j) else None
                h = 16 if P is None else min(P['kind'], 15)
                # basis
                if Rf is not None:
                    pi = Rf['basis']; cb = ('Basis', 1, 0)
                else:
                    if P is not None and (P['kind'] in (HSTART, HCONT) or ('segr_basis_value' in VAR and P['kind'] in (VSTART, VCONT))):
                        pi = P['basis']
                    elif P is not None:
                        pi = P['basis'] + 1
                    else:
                        pi = 0
                    cb = ('Basis', 0, h)
                basis = s32(pi + rd.value(cx(cb)))
                if basis < 0 or basis > 255:
                    raise DecodeError("Corrupt", "basis")
                # time
                if Rf is not None:
                    pi = Rf['kind']; ct_ = ('Time', 1, 0)
                else:
                    pi = 0; ct_ = ('Time', 0, h)
                kind = s32(pi + rd.value(cx(ct_)))
                if not 0 <= kind <= 10:
                    raise DecodeError("Corrupt", "time kind")
                M = 0.0
                if kind in HAS_M:
                    if Rf is not None and Rf['kind'] in HAS_M:
                        bits = (f32bits(Rf['M']) + rd.value(cx('M_Ref'))) & 0xffffffff
                    elif PM is not None and PM['kind'] == kind and PM['basis'] != basis:
                        bits = (f32bits(PM['M']) + rd.value(cx('M_Piece'))) & 0xffffffff
                    elif kind in (EXP, TRIG):
                        bits = (last_M[kind] + rd.value(cx('M_Value'))) & 0xffffffff
                    else:
                        dl = rd.value(cx(('Knot_Delta', min(mclass(dprev), 9))))
                        dprev = dl
                        g = G.get(basis, 0)
                        pib = 0 if n == 0 else f32bits(f32(float(g + dl) / float(n)))
                        bits = (pib + rd.value(cx('Knot_Residual'))) & 0xffffffff
                    M = bits2f32(bits)
                    if kind in (EXP, TRIG) and ('segr_lastM_c_only' not in VAR or not (Rf is not None and Rf['kind'] in HAS_M) and not (PM is not None and PM['kind'] == kind and PM['basis'] != basis)):
                        last_M[kind] = bits
                    if n > 0 and math.isfinite(M) and abs(M) <= 2:
                        x = M * n
                        gg = int(math.floor(abs(x) + 0.5)) * (1 if x >= 0 else -1)
                        if abs(gg - G.get(basis, 0)) <= (1 << 30):
                            G[basis] = gg
                step = 0
                if kind not in NO_COEF:
                    if Rf is not None and Rf['kind'] not in NO_COEF:
                        step = s32(Rf['s'] + rd.value(cx(('Step', 0))))
                    elif PC is not None:
                        step = s32(PC['s'] + rd.value(cx(('Step', 1))))
                    else:
                        step = s32(last_step + rd.value(cx(('Step', 2))))
                    if not -128 <= step <= 127:
                        raise DecodeError("Corrupt", "step")
                    if 'segr_laststep_path2' not in VAR or not ((Rf is not None and Rf['kind'] not in NO_COEF) or PC is not None):
                        last_step = step
                t = dict(slot=i, basis=basis, kind=kind, M=M, s=step, q=[0] * 8)
                sl.append(t); terms.append(t)
                P = t
                if kind in HAS_M:
                    PM = t
                if kind not in NO_COEF:
                    PC = t
            slots.append(sl)
        if segq:
            rd.finish()
            self._qrans(r.rest(), terms)
        else:
            self._qstream(rd, terms, True)
        self._finish_seg(s, terms, counts)

    def c_SEGG(self, r, off, size):
        s = self._seg_fixed(r)
        s.grid = True
        g = r.f32(); pred = r.u8()
        if not (2.0 ** -40 <= g <= 2.0 ** 30):
            raise DecodeError("Corrupt", "grid step")
        if not 1 <= pred <= 4:
            raise DecodeError("Corrupt", "grid predictor")
        nf = s.fe - s.fb + 1
        n = 3 * self.V
        q = [0] * (n * nf)
        for i in range(n * nf):
            d = r.zvarint()
            f = i // n
            if f == 0:
                pi = q[i - 3] if i >= 3 else 0
            else:
                p = q[i - n]
                vtx = (i % n) // 3
                if pred == 1:
                    pi = p
                elif pred == 2:
                    pi = 2 * q[i - n] - q[i - 2 * n] if f >= 2 else p
                elif pred == 3:
                    pi = p + (q[i - 3] - q[i - n - 3]) if vtx >= 1 else p
                else:
                    if vtx >= 1 and f >= 2:
                        pi = (2 * q[i - n] - q[i - 2 * n]) + (q[i - 3] - (2 * q[i - n - 3] - q[i - 2 * n - 3]))
                    else:
                        pi = p
            q[i] = pi + d
            if abs(q[i]) > (1 << 30):
                raise DecodeError("Corrupt", "grid q")
        s.g = g; s.q = q; s.nf = nf
        self.segs.append(s)

    def c_CORR(self, r, off, size):
        raise DecodeError("UnsupportedVersion", "CORR")


# ---------------------------------------------------------------- evaluation
def hfun(sig):
    # §12.3 Hermite functions, as written there
    if 'h_expanded' in VAR:
        s2 = sig * sig; s3 = s2 * sig
        return 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + sig, -2 * s3 + 3 * s2, s3 - s2
    om = 1.0 - sig
    h00 = (1.0 + 2.0 * sig) * (om * om)
    h10 = sig * (om * om)
    h01 = (sig * sig) * (3.0 - 2.0 * sig)
    h11 = (sig * sig) * (sig - 1.0)
    return h00, h10, h01, h11


SQ = 0.70710678118654752440


def space(kind, K, u):
    if kind == 0:
        return (1.0, u, u * u, u * u * u)
    if kind == 1:
        return (math.exp(K * (u - 1.0)), math.exp(-K * u), math.cos(K * u), math.sin(K * u))
    L = K * SQ
    e1 = math.exp(L * (u - 1.0)); e2 = math.exp(-L * u)
    c = math.cos(L * u); s = math.sin(L * u)
    return (e1 * c, e1 * s, e2 * c, e2 * s)


def timef(kind, M, tau):
    if kind == POLY01:
        return 1.0, tau
    if kind == EXP:
        return math.exp(M * (tau - 1.0)), math.exp(-M * tau)
    if kind == TRIG:
        return math.cos(M * tau), math.sin(M * tau)
    if kind == POLY23:
        return tau * tau, tau * tau * tau
    raise ValueError(kind)


class Evaluator:
    def __init__(self, f, f32mode=True):
        self.f = f
        self.f32mode = f32mode
        # precompute S per curve, axis, basis, point
        self.S = []
        for i in range(f.C):
            row = []
            for a in range(3):
                us = f.u[i][a]
                row.append([[space(f.bkinds[i][a][b], f.bK[i][a][b], u) for u in us] for b in range(len(f.bkinds[i][a]))])
            self.S.append(row)
        self.chain_cache = {}

    def seg_index(self, t):
        f = self.f
        idx = 0
        for i, s in enumerate(f.segs):
            if s.t0 <= t:
                idx = i
        return idx

    # resolve Hermite/Value chains of segment si, slot, basis -> list of pieces
    def chains(self, si, slot):
        key = (si, slot)
        if key in self.chain_cache:
            return self.chain_cache[key]
        f = self.f
        seg = f.segs[si]
        res = {}
        if seg.grid:
            self.chain_cache[key] = res
            return res
        byb = {}
        for t in seg.slots[slot]:
            if t['kind'] in HERM or t['kind'] in VALK:
                byb.setdefault(t['basis'], []).append(t)
        for b, lst in byb.items():
            start = lst[0]
            if start['kind'] in VALK:
                res[b] = self._value_chain(si, slot, b, lst)
            else:
                res[b] = self._herm_chain(si, slot, b, lst)
        self.chain_cache[key] = res
        return res

    def _prev_last(self, si, slot, b):
        # previous segment's chain on (slot, b): returns (E_last coeffs (8), k'_{K'-1}, d')
        f = self.f
        prev = self.chains(si - 1, slot)[b]
        ps = f.segs[si - 1]
        return prev, ps.t1 - ps.t0

    def _herm_chain(self, si, slot, b, lst):
        f = self.f
        seg = f.segs[si]
        d = seg.t1 - seg.t0
        start = lst[0]
        pieces = []  # (k_lo, k_hi, A(8), E(8))
        ends = []
        jump = None
        klo = 0.0
        prevE = None; prevlen = None
        for t in lst[1:]:
            if t['kind'] == HJUMP:
                jump = t
                continue
            k = float(t['M'])
            E = t['c']
            if not pieces:
                if start['kind'] == HSTART:
                    A = list(start['c'])
                else:
                    prev, dp = self._prev_last(si, slot, b)
                    pk_lo, pk_hi, pA, pE = prev[-1]
                    A = [pE[j] for j in range(4)] + [(pE[4 + j] * ((k * d) / ((1.0 - pk_lo) * dp)) if 'cont_ratio' in VAR else pE[4 + j] * (k * d) / ((1.0 - pk_lo) * dp)) for j in range(4)]
            elif jump is not None:
                A = list(jump['c'])
            else:
                A = [prevE[j] for j in range(4)] + [(prevE[4 + j] * ((k - klo) / prevlen) if 'rescale_ratio' in VAR else prevE[4 + j] * (k - klo) / prevlen) for j in range(4)]
            jump = None
            pieces.append((klo, k, A, E))
            prevE = E; prevlen = k - klo
            klo = k
        return pieces

    def _value_chain(self, si, slot, b, lst):
        f = self.f
        seg = f.segs[si]
        d = seg.t1 - seg.t0
        start = lst[0]
        knots = [t for t in lst[1:]]
        K = len(knots)
        ks = [0.0] + [float(t['M']) for t in knots]
        ks[K] = 1.0
        Vv = [None] + [t['c'][:4] for t in knots]
        if start['kind'] == VSTART:
            Vv[0] = start['c'][:4]
            A = list(Vv[0]) + [((Vv[1][j] - Vv[0][j]) / (ks[1] - ks[0])) * (ks[1] - ks[0]) for j in range(4)]
        else:
            prev, dp = self._prev_last(si, slot, b)
            pk_lo, pk_hi, pA, pE = prev[-1]
            Vv[0] = pE[:4]
            A = [pE[j] for j in range(4)] + [(pE[4 + j] * ((ks[1] * d) / ((1.0 - pk_lo) * dp)) if 'cont_ratio' in VAR else pE[4 + j] * (ks[1] * d) / ((1.0 - pk_lo) * dp)) for j in range(4)]
        pieces = []
        prevE = None
        for i in range(1, K + 1):
            Dd = []
            for j in range(4):
                if i < K:
                    Dd.append((Vv[i + 1][j] - Vv[i - 1][j]) / (ks[i + 1] - ks[i - 1]))
                else:
                    Dd.append((Vv[K][j] - Vv[K - 1][j]) / (ks[K] - ks[K - 1]))
            if 'value_slope_noreorder' in VAR:
                E = list(Vv[i]) + [((Vv[i + 1][j] - Vv[i - 1][j]) * (ks[i] - ks[i - 1]) / (ks[i + 1] - ks[i - 1]) if i < K else (Vv[K][j] - Vv[K - 1][j])) for j in range(4)]
            else:
                E = list(Vv[i]) + [Dd[j] * (ks[i] - ks[i - 1]) for j in range(4)]
            if i == 1:
                Ai = A
            else:
                Ai = [prevE[j] for j in range(4)] + [(prevE[4 + j] * ((ks[i] - ks[i - 1]) / (ks[i - 1] - ks[i - 2])) if 'rescale_ratio' in VAR else prevE[4 + j] * (ks[i] - ks[i - 1]) / (ks[i - 1] - ks[i - 2])) for j in range(4)]
            pieces.append((ks[i - 1], ks[i], Ai, E))
            prevE = E
        return pieces

    def kappa(self, si, slot, tau):
        f = self.f
        seg = f.segs[si]
        i, a = divmod(slot, 3)
        nb = len(f.bkinds[i][a])
        kap = [[0.0] * 4 for _ in range(nb)]
        ch = self.chains(si, slot)
        for b in sorted(ch):
            pieces = ch[b]
            sel = pieces[-1]
            for pc in pieces:
                if pc[1] > tau:
                    sel = pc; break
            klo, khi, A, E = sel
            sig = (tau - klo) / (khi - klo)
            h00, h10, h01, h11 = hfun(sig)
            for bb in range(4):
                kap[b][bb] += (A[bb] * h00 + A[4 + bb] * h10) + E[bb] * h01 + E[4 + bb] * h11
        for t in seg.slots[slot]:
            if t['kind'] in (POLY01, EXP, TRIG, POLY23):
                T0, T1 = timef(t['kind'], float(t['M']), tau)
                c = t['c']; kb = kap[t['basis']]
                for bb in range(4):
                    kb[bb] += c[bb] * T0 + c[4 + bb] * T1
        return kap

    def motion(self, t):
        f = self.f
        t = min(max(t, f.t_start), f.t_end)
        K = f.K
        s = (t - f.t_start) * f.fps / f.kstep
        s = min(max(s, 0.0), K - 1.0)
        if abs(s - round(s)) < 1e-9:
            s = float(round(s))
        if K == 1:
            s = 0.0; k = 0
        else:
            k = min(int(math.floor(s)), K - 2)
        rho = s - k
        mats = []
        for p in range(f.P):
            ch = []
            for c in range(6):
                v = f.knots[p][c]
                if K == 1 or rho == 0:
                    ch.append(v[k])
                else:
                    mk = v[k + 1] - v[k] if k == 0 else (v[k + 1] - v[k - 1]) / 2
                    mk1 = v[k + 1] - v[k] if k + 2 >= K else (v[k + 2] - v[k]) / 2
                    r2 = rho * rho; r3 = r2 * rho
                    h00 = 2 * r3 - 3 * r2 + 1; h10 = r3 - 2 * r2 + rho; h01 = -2 * r3 + 3 * r2; h11 = r3 - r2
                    ch.append(h00 * v[k] + h10 * mk + h01 * v[k + 1] + h11 * mk1)
            rx, ry, rz, Tx, Ty, Tz = ch
            th2 = rx * rx + ry * ry + rz * rz
            th = math.sqrt(th2)
            if th < 1e-4:
                A = 1 - th2 / 6; B = 0.5 - th2 / 24
            else:
                A = math.sin(th) / th; B = (1 - math.cos(th)) / th2
            Rm = [[1 - B * (ry * ry + rz * rz), -A * rz + B * rx * ry, A * ry + B * rx * rz],
                  [A * rz + B * rx * ry, 1 - B * (rx * rx + rz * rz), -A * rx + B * ry * rz],
                  [-A * ry + B * rx * rz, A * rx + B * ry * rz, 1 - B * (rx * rx + ry * ry)]]
            cp = f.pivots[p]
            Tt = (Tx, Ty, Tz)
            o = [cp[a] + Tt[a] - (Rm[a][0] * cp[0] + Rm[a][1] * cp[1] + Rm[a][2] * cp[2]) for a in range(3)]
            mats.append((Rm, o))
        return mats

    def eval(self, t, tol=False):
        """positions at t (§12.13 between frames when Header_Flags bit 3 is set); with tol=True also the
        §12.9 tolerance per vertex and axis (without the 1e-5 D part), at source frames only"""
        f = self.f
        if not f.flags & 8:
            return self.eval_closed(t, tol)
        t = min(max(t, f.t_start), f.t_end)
        F = f.F
        s = (t - f.t_start) * f.fps
        s = min(max(s, 0.0), float(F - 1))
        r = float(round(s))
        if abs(s - r) < 1e-9:
            s = r
        if s == int(s) or F == 1:
            return self.eval_closed(f.t_start + int(s) / f.fps, tol)
        k = int(math.floor(s))
        u = s - k
        u2 = u * u
        u3 = u2 * u
        c = [0.5 * (2.0 * u2 - u - u3), 0.5 * (2.0 - 5.0 * u2 + 3.0 * u3),
             0.5 * (u + 4.0 * u2 - 3.0 * u3), 0.5 * (u3 - u2)]
        cut = set(f.cuts)
        if k in cut:
            c = [0.0, 1.0 - u, u, 0.0]
        else:
            if k == 0 or (k - 1) in cut:
                c[1] = c[1] + 2.0 * c[0]
                c[2] = c[2] - c[0]
                c[0] = 0.0
            if k + 2 == F or (k + 1) in cut:
                c[2] = c[2] + 2.0 * c[3]
                c[1] = c[1] - c[3]
                c[3] = 0.0
        w = [f32(x) for x in c]
        X = [self.eval_closed(f.t_start + (k - 1 + j) / f.fps) if c[j] != 0.0 else None for j in range(4)]
        out = []
        for v in range(f.V):
            p = []
            for a in range(3):
                terms = [f32(w[j] * X[j][v][a]) if c[j] != 0.0 else 0.0 for j in range(4)]
                p.append(f32(f32(f32(terms[0] + terms[1]) + terms[2]) + terms[3]))
            out.append(p)
        return out

    def eval_closed(self, t, tol=False):
        """§12.2-12.12: the closed form (or grid segment) at t"""
        f = self.f
        self.tol = [[0.0, 0.0, 0.0] for _ in range(f.V)] if tol else None
        F32 = f32 if self.f32mode else (lambda x: x)
        t = min(max(t, f.t_start), f.t_end)
        si = self.seg_index(t)
        seg = f.segs[si]
        out = [[0.0, 0.0, 0.0] for _ in range(f.V)]
        if seg.t1 == seg.t0:
            tau = 0.0
        else:
            tau = (t - seg.t0) / (seg.t1 - seg.t0)
        if seg.grid:
            b, e = seg.fb, seg.fe
            s = (t - f.t_start) * f.fps - b
            s = min(max(s, 0.0), float(e - b))
            if abs(s - round(s)) < 1e-9:
                s = float(round(s))
            k = int(math.floor(s))
            if e > b:
                k = min(k, e - b - 1)
            w = s - k
            n = 3 * f.V
            g = seg.g
            for v in range(f.V):
                for a in range(3):
                    q0 = seg.q[k * n + 3 * v + a] * g
                    if w == 0:
                        x = q0
                    else:
                        q1 = seg.q[(k + 1) * n + 3 * v + a] * g
                        x = (1 - w) * q0 + w * q1
                    out[v][a] = f32(x)
            return out
        for i in range(f.C):
            ch = f.chains[i]
            for a in range(3):
                kap = self.kappa(si, 3 * i + a, tau)
                kap = [[F32(x) for x in kb] for kb in kap]
                Sa = self.S[i][a]
                offs = f.offsets[i][a] if f.offsets[i] is not None else None
                for n, v in enumerate(ch):
                    w = F32(offs[n]) if offs else 0.0
                    for b in range(len(kap)):
                        S = Sa[b][n]; kb = kap[b]
                        if self.f32mode:
                            S = [f32(x) for x in S]
                            p0 = f32(kb[0] * S[0]); p1 = f32(kb[1] * S[1]); p2 = f32(kb[2] * S[2]); p3 = f32(kb[3] * S[3])
                            if 'sum_f64' in VAR:
                                w = f32(w + (kb[0] * S[0] + kb[1] * S[1] + kb[2] * S[2] + kb[3] * S[3]))
                            elif 'w_noround' in VAR:
                                w = w + f32(f32(f32(p0 + p1) + p2) + p3)
                            else:
                                w = f32(w + f32(f32(f32(p0 + p1) + p2) + p3))
                        else:
                            w = w + (kb[0] * S[0] + kb[1] * S[1] + kb[2] * S[2] + kb[3] * S[3])
                    out[v][a] = w
                    if tol:
                        acc = abs(offs[n]) if offs else 0.0
                        for b in range(len(kap)):
                            acc += sum(abs(kap[b][bb] * Sa[b][n][bb]) for bb in range(4))
                        self.tol[v][a] = 2.0 ** -20 * acc
        if f.flags & 1:
            mats = self.motion(t)
            if self.f32mode and 'motion_f64' not in VAR:
                mats = [([[f32(x) for x in row] for row in Rm], [f32(x) for x in o]) for Rm, o in mats]
            res = []
            for v in range(f.V):
                Rm, o = mats[f.vparts[v]]
                l = out[v]
                x = []
                for a in range(3):
                    if self.f32mode and 'motion_f64' not in VAR:
                        y = f32(f32(f32(f32(Rm[a][0] * l[0]) + f32(Rm[a][1] * l[1])) + f32(Rm[a][2] * l[2])) + o[a])
                    else:
                        y = Rm[a][0] * l[0] + Rm[a][1] * l[1] + Rm[a][2] * l[2] + o[a]
                    x.append(y)
                res.append(x)
                if tol:
                    nm = max(sum(abs(y) for y in row) for row in Rm)
                    lt = max(self.tol[v])
                    self.tol[v] = [lt * nm + 2.0 ** -20 * (sum(abs(Rm[a][j] * l[j]) for j in range(3)) + abs(o[a])) for a in range(3)]
            out = res
        return [[f32(x) for x in p] for p in out]


def read_pc2(path):
    d = open(path, 'rb').read()
    assert d[:12] == b'POINTCACHE2\0'
    ver, nv, start, rate, ns = struct.unpack_from('<iiffi', d, 12)
    frames = []
    p = 32
    for s in range(ns):
        fr = struct.unpack_from('<%df' % (3 * nv), d, p); p += 12 * nv
        frames.append([fr[3 * i:3 * i + 3] for i in range(nv)])
    return dict(nv=nv, start=start, rate=rate, frames=frames)


def main():
    import argparse
    ap = argparse.ArgumentParser()
    ap.add_argument('file')
    ap.add_argument('--info', action='store_true')
    ap.add_argument('--t', type=float)
    ap.add_argument('-o')
    ap.add_argument('--f64', action='store_true', help='steps 3-4 in binary64 instead of binary32')
    a = ap.parse_args()
    f = File(open(a.file, 'rb').read())
    if a.info or a.t is None:
        print(json.dumps(dict(version=f"{f.vmaj}.{f.vmin}", chunks=f.chunks, V=f.V, T=f.T, C=f.C,
                              segments=[dict(t0=s.t0, t1=s.t1, fb=s.fb, fe=s.fe, grid=s.grid,
                                             terms=0 if s.grid else s.nterms) for s in f.segs]), indent=1))
        return
    ev = Evaluator(f, not a.f64)
    pos = ev.eval(a.t)
    out = open(a.o, 'w') if a.o else sys.stdout
    for p in pos:
        out.write("v %.9g %.9g %.9g\n" % tuple(p))


if __name__ == '__main__':
    main()
