// stardec's thin C binding to TetGen (tetgenio in, tetgenio out).
//
// Copyright (c) the stardec authors. This shim file is licensed MIT OR Apache-2.0, like
// stardec. It is compiled against `tetgen.h` from the `tritet` crate's sources and linked to
// the TetGen objects that `tritet` builds (TetGen itself is AGPL-3.0; see src/tetrahedralize.rs).
//
// TetGen reports failure by `throw int` (TETLIBRARY build: terminatetetgen) and may throw
// std::bad_alloc; every exception is caught here and turned into an error code + message, so
// no C++ exception ever unwinds into Rust. TetGen is not thread-safe: the Rust caller holds a
// process-wide mutex around every call into this file.

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <new>

#include "tetgen.h"

namespace {

struct Output {
    tetgenio out;
};

void set_message(char *msg, size_t len, const char *text) {
    if (msg == nullptr || len == 0) {
        return;
    }
    std::snprintf(msg, len, "%s", text);
}

const char *describe(int code) {
    switch (code) {
    case 1:
        return "TetGen ran out of memory";
    case 2:
        return "TetGen hit an internal error";
    case 3:
        return "TetGen detected a self-intersection of the input surface";
    case 4:
        return "TetGen detected a very small input feature (below its tolerance -T)";
    case 5:
        return "TetGen detected two very close input facets";
    case 10:
        return "TetGen rejected the input (invalid input data or switches)";
    default:
        return "TetGen failed";
    }
}

}  // namespace

extern "C" {

// Run TetGen. `triangles` may be NULL with `n_triangles == 0` (plain Delaunay of the points,
// in which case `switches` must not contain 'p'). On success returns an opaque handle (free it
// with stardec_tetgen_free) and sets *code = 0. On failure returns NULL, sets *code to TetGen's
// code (or -1 for an unknown exception, -2 for bad arguments) and writes a message.
void *stardec_tetgen_run(const char *switches, const double *points, int32_t n_points,
                         const int32_t *triangles, int32_t n_triangles, int32_t *code,
                         char *message, size_t message_len) {
    *code = 0;
    if (switches == nullptr || points == nullptr || n_points < 0 || n_triangles < 0 ||
        (n_triangles > 0 && triangles == nullptr)) {
        *code = -2;
        set_message(message, message_len, "invalid arguments to the TetGen shim");
        return nullptr;
    }
    Output *result = nullptr;
    try {
        tetgenio in;  // its destructor frees every list allocated below with new[]
        in.firstnumber = 0;
        in.mesh_dim = 3;
        in.numberofpoints = n_points;
        in.pointlist = new double[static_cast<size_t>(n_points) * 3];
        std::memcpy(in.pointlist, points, sizeof(double) * 3 * static_cast<size_t>(n_points));
        if (n_triangles > 0) {
            in.numberoffacets = n_triangles;
            in.facetlist = new tetgenio::facet[n_triangles];
            for (int32_t f = 0; f < n_triangles; f++) {
                tetgenio::init(&in.facetlist[f]);
            }
            for (int32_t f = 0; f < n_triangles; f++) {
                tetgenio::facet *fac = &in.facetlist[f];
                fac->polygonlist = new tetgenio::polygon[1];
                fac->numberofpolygons = 1;
                tetgenio::polygon *p = &fac->polygonlist[0];
                tetgenio::init(p);
                p->vertexlist = new int[3];
                p->numberofvertices = 3;
                for (int k = 0; k < 3; k++) {
                    p->vertexlist[k] = triangles[3 * static_cast<size_t>(f) + k];
                }
            }
        }
        result = new Output;
        // TetGen's prototype takes `char const *` in this (tritet) version.
        tetrahedralize(switches, &in, &result->out);
        return result;
    } catch (int x) {
        delete result;
        *code = (x == 0) ? -1 : x;
        set_message(message, message_len, describe(x));
    } catch (std::bad_alloc &) {
        delete result;
        *code = 1;
        set_message(message, message_len, describe(1));
    } catch (...) {
        delete result;
        *code = -1;
        set_message(message, message_len, "TetGen threw an unknown exception");
    }
    return nullptr;
}

int32_t stardec_tetgen_num_points(const void *handle) {
    return static_cast<const Output *>(handle)->out.numberofpoints;
}

int32_t stardec_tetgen_num_tets(const void *handle) {
    return static_cast<const Output *>(handle)->out.numberoftetrahedra;
}

int32_t stardec_tetgen_num_corners(const void *handle) {
    return static_cast<const Output *>(handle)->out.numberofcorners;
}

// Copy points (3 per point) and tets (4 per tet: the first four corners) into caller buffers
// sized from the counts above.
void stardec_tetgen_copy(const void *handle, double *points, int32_t *tets) {
    const tetgenio &out = static_cast<const Output *>(handle)->out;
    if (out.pointlist != nullptr) {
        std::memcpy(points, out.pointlist, sizeof(double) * 3 * static_cast<size_t>(out.numberofpoints));
    }
    if (out.tetrahedronlist != nullptr) {
        const int corners = out.numberofcorners;
        for (int32_t t = 0; t < out.numberoftetrahedra; t++) {
            for (int k = 0; k < 4; k++) {
                tets[4 * static_cast<size_t>(t) + k] =
                    out.tetrahedronlist[static_cast<size_t>(t) * corners + k];
            }
        }
    }
}

void stardec_tetgen_free(void *handle) {
    delete static_cast<Output *>(handle);
}

}  // extern "C"
