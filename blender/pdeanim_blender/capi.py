# The pdeanim C API (runtime/pdeanim.h) through ctypes, from libpdeanim.so.
#
# No bpy in this module: the add-on, its tests and plain Python scripts share it.
import ctypes
import os
import threading

_lib = None
_lib_path = None


def _candidates(preferred=""):
    here = os.path.dirname(os.path.abspath(__file__))
    out = []
    if preferred:
        out.append(preferred)
    if os.environ.get("PDEANIM_LIB"):
        out.append(os.environ["PDEANIM_LIB"])
    out.append(os.path.join(here, "lib", "libpdeanim.so"))  # the installable zip
    # Loaded from a source tree: <repo>/blender/pdeanim_blender -> <repo>/build/lib.
    out.append(os.path.join(here, "..", "..", "build", "lib", "libpdeanim.so"))
    return out


def find_library(preferred=""):
    """The first libpdeanim.so that exists, or None."""
    for p in _candidates(preferred):
        if p and os.path.isfile(p):
            return os.path.abspath(p)
    return None


def load(preferred=""):
    """Loads libpdeanim.so once; raises OSError naming the places looked at."""
    global _lib, _lib_path
    path = find_library(preferred)
    if path is None:
        raise OSError("libpdeanim.so not found (looked at: " + ", ".join(p for p in _candidates(preferred) if p) +
                      "); build it with `cmake --build build --target pdeanim_shared` or set the add-on's library path")
    if _lib is not None and path == _lib_path:
        return _lib
    lib = ctypes.CDLL(path)
    P = ctypes.c_void_p
    lib.pdeanim_result_string.restype = ctypes.c_char_p
    lib.pdeanim_result_string.argtypes = [ctypes.c_int]
    lib.pdeanim_open_file.restype = ctypes.c_int
    lib.pdeanim_open_file.argtypes = [ctypes.c_char_p, ctypes.POINTER(P)]
    for name in ("pdeanim_vertex_count", "pdeanim_triangle_count", "pdeanim_source_frames", "pdeanim_segment_count"):
        getattr(lib, name).restype = ctypes.c_uint32
        getattr(lib, name).argtypes = [P]
    for name in ("pdeanim_time_start", "pdeanim_time_end", "pdeanim_source_fps"):
        getattr(lib, name).restype = ctypes.c_double
        getattr(lib, name).argtypes = [P]
    lib.pdeanim_triangles.restype = ctypes.c_int
    lib.pdeanim_triangles.argtypes = [P, ctypes.POINTER(ctypes.c_uint32)]
    lib.pdeanim_evaluate.restype = ctypes.c_int
    lib.pdeanim_evaluate.argtypes = [P, ctypes.c_double, ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_float)]
    lib.pdeanim_prefetch.restype = ctypes.c_int
    lib.pdeanim_prefetch.argtypes = [P, ctypes.c_double]
    lib.pdeanim_evaluate_error.restype = ctypes.c_char_p
    lib.pdeanim_evaluate_error.argtypes = []
    lib.pdeanim_last_error.restype = ctypes.c_char_p
    lib.pdeanim_last_error.argtypes = [P]
    lib.pdeanim_close.restype = None
    lib.pdeanim_close.argtypes = [P]
    _lib, _lib_path = lib, path
    return lib


class Decoder:
    """One open .pdeanim file: counts, time range, triangles, positions at any t."""

    def __init__(self, path, library=""):
        self.lib = load(library)
        self.handle = ctypes.c_void_p()
        r = self.lib.pdeanim_open_file(os.fsencode(path), ctypes.byref(self.handle))
        if r != 0:
            raise ValueError("%s: %s" % (path, self.lib.pdeanim_result_string(r).decode()))
        self.path = path
        self.vertex_count = self.lib.pdeanim_vertex_count(self.handle)
        self.triangle_count = self.lib.pdeanim_triangle_count(self.handle)
        self.t_start = self.lib.pdeanim_time_start(self.handle)
        self.t_end = self.lib.pdeanim_time_end(self.handle)
        self.fps = self.lib.pdeanim_source_fps(self.handle)
        self.frames = self.lib.pdeanim_source_frames(self.handle)
        self.segments = self.lib.pdeanim_segment_count(self.handle)
        self._buf = (ctypes.c_float * (3 * self.vertex_count))()
        # prefetch_ahead: one worker thread, started on first use, decoding the latest t asked.
        self._ahead = None
        self._ahead_cv = threading.Condition()
        self._ahead_t = None
        self._ahead_stop = False
        self.prefetches = 0

    def triangles(self):
        """The triangles as a flat list of 3 * triangle_count vertex indices."""
        out = (ctypes.c_uint32 * (3 * self.triangle_count))()
        r = self.lib.pdeanim_triangles(self.handle, out)
        if r != 0:
            raise ValueError("%s: %s" % (self.path, self.lib.pdeanim_last_error(self.handle).decode()))
        return list(out)

    def evaluate(self, t):
        """Positions at t seconds (clamped to the file's range) as a ctypes float array
        of 3 * vertex_count, valid until the next call."""
        r = self.lib.pdeanim_evaluate(self.handle, float(t), self._buf, None)
        if r != 0:
            raise ValueError("%s: t = %g: %s" % (self.path, t, self.lib.pdeanim_evaluate_error().decode()))
        return self._buf

    def segment_seconds(self):
        """The length of one segment, the distance to prefetch ahead of playback."""
        return (self.t_end - self.t_start) / max(1, self.segments)

    def prefetch(self, t):
        """Decodes what an evaluation at t will need into the handle's spare slot
        (pdeanim_prefetch); may run on another thread than evaluate."""
        self.prefetches += 1
        return self.lib.pdeanim_prefetch(self.handle, float(t))

    def prefetch_ahead(self, t):
        """prefetch(t) on the decoder's worker thread, so that the caller does not wait:
        ctypes releases the GIL for the call. Only the latest t is kept."""
        with self._ahead_cv:
            self._ahead_t = float(t)
            if self._ahead is None:
                self._ahead = threading.Thread(target=self._ahead_loop, name="pdeanim prefetch", daemon=True)
                self._ahead.start()
            self._ahead_cv.notify()

    def _ahead_loop(self):
        while True:
            with self._ahead_cv:
                while self._ahead_t is None and not self._ahead_stop:
                    self._ahead_cv.wait()
                if self._ahead_stop:
                    return
                t, self._ahead_t = self._ahead_t, None
            self.prefetch(t)

    def close(self):
        if self._ahead is not None:  # no prefetch may run during pdeanim_close
            with self._ahead_cv:
                self._ahead_stop = True
                self._ahead_cv.notify()
            self._ahead.join()
            self._ahead = None
        if self.handle:
            self.lib.pdeanim_close(self.handle)
            self.handle = ctypes.c_void_p()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
