/*
 * gl_reference: OpenGL's own fixed-function lighting (Mesa's OSMesa, legacy GL 1.x) as an
 * oracle for Specula's Gouraud shading.
 *
 * It reads one scene description (see the scenes/ folder: camera, global ambient, one material,
 * 1 to 8 lights, one procedural open mesh with per-vertex normals) and
 *   - renders it with glShadeModel(GL_SMOOTH) and GL lighting into an 8-bit RGB PNG,
 *   - writes a grey mask PNG of the interior pixels: those whose 3x3 neighbourhood is
 *     covered, lies on triangles sharing a vertex with the centre pixel's triangle, and
 *     has one facing (front/back, as GL decides it from the window-space winding), so that
 *     silhouettes, occlusion edges and front/back seams are left out,
 *   - writes the same scene as a Specula TOML scene (inline [[mesh]] with positions,
 *     normals and indices, every float printed with 9 significant digits so that both
 *     programs see the same f32 values),
 *   - prints the vertices whose lit colour has a channel above 1 (GL clamps each vertex
 *     colour to [0, 1] before interpolating) and the GL renderer string.
 *
 * Usage:
 *   gl_reference SCENE.txt --local-viewer 0|1 --two-side 0|1
 *                [--png gl.png] [--mask mask.png] [--toml scene.toml] [--toml-keys 0|1]
 *                [--separate-specular 0|1] [--clamp-vertex 0|1] [--front-face ccw|cw]
 * --toml-keys 0 leaves local_viewer/two_side out of the TOML (for a Specula that does
 * not know them yet; it then behaves as local_viewer = true, two_side = true).
 * Diagnostics (not OpenGL 1.x defaults): --clamp-vertex 0 turns off the clamp of each lit
 * vertex colour to [0, 1] (glClampColor(GL_CLAMP_VERTEX_COLOR, GL_FALSE), GL 3.0), so the
 * colours are interpolated unclamped and clamped only when written, as Specula does;
 * --front-face cw makes clockwise triangles GL's front faces (glFrontFace(GL_CW)).
 *
 * Build: cc -O2 -o gl_reference gl_reference.c -lOSMesa -lm
 * (Debian 12: libosmesa6-dev from bookworm-backports for headers/library, libgl-dev for
 * GL/gl.h; no GLU: the matrices are written here.)
 */
#define GL_GLEXT_PROTOTYPES
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_LIGHTS 8

typedef struct {
    float position[4];
    float ambient[3], diffuse[3], specular[3];
    float spot_direction[3];
    float spot_cutoff, spot_exponent;
    float kc, kl, kq;
} Light;

typedef struct {
    int width, height;
    float eye[3], target[3], up[3];
    float fov_y, znear, zfar;
    float global_ambient[3];
    float m_ambient[3], m_diffuse[3], m_specular[3], m_emission[3], m_shininess;
    int light_count;
    Light lights[MAX_LIGHTS];
    /* mesh */
    char mesh_kind[32];
    float center[3], axis[3], radius, theta_max_deg, phi_max_deg, length;
    int slices, stacks, flip_winding;
} Scene;

typedef struct {
    int vertex_count, triangle_count;
    float (*pos)[3];
    float (*nrm)[3];
    int (*tri)[3];
} Mesh;

static void die(const char *msg, const char *arg) {
    fprintf(stderr, "gl_reference: %s%s%s\n", msg, arg ? ": " : "", arg ? arg : "");
    exit(2);
}

/* ---------------------------------------------------------------- scene file ---- */

static char *tok_next(char **cursor) {
    char *s = *cursor;
    while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n') s++;
    if (!*s) return NULL;
    char *start = s;
    while (*s && *s != ' ' && *s != '\t' && *s != '\r' && *s != '\n') s++;
    if (*s) *s++ = 0;
    *cursor = s;
    return start;
}

static float num(char **cursor, const char *what) {
    char *t = tok_next(cursor);
    if (!t) die("missing number after", what);
    char *end;
    float v = strtof(t, &end);
    if (*end) die("not a number", t);
    return v;
}

static void vec(char **cursor, float *out, int n, const char *what) {
    for (int i = 0; i < n; i++) out[i] = num(cursor, what);
}

static void light_defaults(Light *l) {
    memset(l, 0, sizeof *l);
    l->position[2] = 1.0f; /* (0, 0, 1, 0) */
    l->spot_direction[2] = -1.0f;
    l->spot_cutoff = 180.0f;
    l->kc = 1.0f;
}

static void read_scene(const char *path, Scene *s) {
    FILE *f = fopen(path, "r");
    if (!f) die("cannot open", path);
    memset(s, 0, sizeof *s);
    s->width = 320; s->height = 240;
    s->eye[2] = 5; s->up[1] = 1; s->fov_y = 45; s->znear = 0.05f; s->zfar = 100;
    for (int i = 0; i < 3; i++) { s->global_ambient[i] = 0.2f; s->m_ambient[i] = 0.2f; s->m_diffuse[i] = 0.8f; }
    s->axis[1] = 1; s->radius = 1; s->slices = 32; s->stacks = 16; s->theta_max_deg = 120;
    s->phi_max_deg = 90; s->length = 2;
    strcpy(s->mesh_kind, "cut_sphere");
    char line[1024];
    while (fgets(line, sizeof line, f)) {
        char *hash = strchr(line, '#');
        if (hash) *hash = 0;
        char *c = line;
        char *key = tok_next(&c);
        if (!key) continue;
        if (!strcmp(key, "size")) { s->width = (int)num(&c, key); s->height = (int)num(&c, key); }
        else if (!strcmp(key, "eye")) vec(&c, s->eye, 3, key);
        else if (!strcmp(key, "target")) vec(&c, s->target, 3, key);
        else if (!strcmp(key, "up")) vec(&c, s->up, 3, key);
        else if (!strcmp(key, "fov_y_deg")) s->fov_y = num(&c, key);
        else if (!strcmp(key, "near")) s->znear = num(&c, key);
        else if (!strcmp(key, "far")) s->zfar = num(&c, key);
        else if (!strcmp(key, "global_ambient")) vec(&c, s->global_ambient, 3, key);
        else if (!strcmp(key, "material")) {
            char *k;
            while ((k = tok_next(&c))) {
                if (!strcmp(k, "ambient")) vec(&c, s->m_ambient, 3, k);
                else if (!strcmp(k, "diffuse")) vec(&c, s->m_diffuse, 3, k);
                else if (!strcmp(k, "specular")) vec(&c, s->m_specular, 3, k);
                else if (!strcmp(k, "emission")) vec(&c, s->m_emission, 3, k);
                else if (!strcmp(k, "shininess")) s->m_shininess = num(&c, k);
                else die("unknown material key", k);
            }
        } else if (!strcmp(key, "light")) {
            if (s->light_count == MAX_LIGHTS) die("too many lights", NULL);
            Light *l = &s->lights[s->light_count++];
            light_defaults(l);
            char *k;
            while ((k = tok_next(&c))) {
                if (!strcmp(k, "position")) vec(&c, l->position, 4, k);
                else if (!strcmp(k, "ambient")) vec(&c, l->ambient, 3, k);
                else if (!strcmp(k, "diffuse")) vec(&c, l->diffuse, 3, k);
                else if (!strcmp(k, "specular")) vec(&c, l->specular, 3, k);
                else if (!strcmp(k, "spot_direction")) vec(&c, l->spot_direction, 3, k);
                else if (!strcmp(k, "spot_cutoff")) l->spot_cutoff = num(&c, k);
                else if (!strcmp(k, "spot_exponent")) l->spot_exponent = num(&c, k);
                else if (!strcmp(k, "attenuation")) { l->kc = num(&c, k); l->kl = num(&c, k); l->kq = num(&c, k); }
                else die("unknown light key", k);
            }
            float *d = l->spot_direction;
            float len = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            for (int i = 0; i < 3; i++) d[i] /= len;
        } else if (!strcmp(key, "mesh")) {
            char *kind = tok_next(&c);
            if (!kind || (strcmp(kind, "cut_sphere") && strcmp(kind, "cylinder")))
                die("mesh kind must be cut_sphere or cylinder", kind);
            strcpy(s->mesh_kind, kind);
            char *k;
            while ((k = tok_next(&c))) {
                if (!strcmp(k, "center")) vec(&c, s->center, 3, k);
                else if (!strcmp(k, "axis")) vec(&c, s->axis, 3, k);
                else if (!strcmp(k, "radius")) s->radius = num(&c, k);
                else if (!strcmp(k, "slices")) s->slices = (int)num(&c, k);
                else if (!strcmp(k, "stacks")) s->stacks = (int)num(&c, k);
                else if (!strcmp(k, "theta_max_deg")) s->theta_max_deg = num(&c, k);
                else if (!strcmp(k, "phi_max_deg")) s->phi_max_deg = num(&c, k);
                else if (!strcmp(k, "length")) s->length = num(&c, k);
                else if (!strcmp(k, "flip_winding")) s->flip_winding = (int)num(&c, k);
                else die("unknown mesh key", k);
            }
        } else die("unknown directive", key);
    }
    fclose(f);
    if (s->light_count == 0) die("no light", NULL);
}

/* ---------------------------------------------------------------------- mesh ---- */

static void normalize3(double *v) {
    double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    v[0] /= l; v[1] /= l; v[2] /= l;
}

static void cross3(const double *a, const double *b, double *o) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

/* Snap to what the TOML will hold (9 significant digits round-trips an f32). */
static float snap(double x) {
    char buf[64];
    snprintf(buf, sizeof buf, "%.9g", (float)x);
    return strtof(buf, NULL);
}

/*
 * cut_sphere: a sphere around `axis` (its north pole) from the pole down to polar angle
 * theta_max, open below; outward normals, counter-clockwise seen from outside.
 * cylinder: the part |phi| <= phi_max of an open cylinder around `axis`, `length` long;
 * outward normals, counter-clockwise seen from outside.
 * flip_winding 1 makes every triangle clockwise seen from the side its normals point to
 * (GL then calls that side the back face; Specula still calls it the front).
 */
static int vertex_index(const Scene *s, int cyl, int r, int c) {
    if (cyl) return r * (s->slices + 1) + c;
    return r == 0 ? 0 : 1 + (r - 1) * s->slices + c % s->slices;
}

static void build_mesh(const Scene *s, Mesh *m) {
    double a[3] = {s->axis[0], s->axis[1], s->axis[2]};
    normalize3(a);
    double helper[3] = {1, 0, 0};
    if (fabs(a[0]) > 0.9) { helper[0] = 0; helper[1] = 1; }
    double u[3], w[3];
    cross3(helper, a, u); normalize3(u); /* u, w, a right-handed: u x w = a */
    cross3(a, u, w);
    int cyl = !strcmp(s->mesh_kind, "cylinder");
    int cols = s->slices + 1, rows = s->stacks + 1;
    /* cut_sphere: one pole vertex, and columns wrapping around (no seam copies). */
    m->vertex_count = cyl ? cols * rows : 1 + s->stacks * s->slices;
    m->pos = calloc(m->vertex_count, sizeof *m->pos);
    m->nrm = calloc(m->vertex_count, sizeof *m->nrm);
    m->tri = calloc(2 * s->slices * s->stacks, sizeof *m->tri);
    for (int r = 0; r < rows; r++) {
        for (int c = 0; c < cols; c++) {
            if (!cyl && ((r == 0 && c > 0) || c == s->slices)) continue;
            double p[3], n[3];
            if (cyl) {
                double phi = (-1.0 + 2.0 * c / s->slices) * s->phi_max_deg * M_PI / 180.0;
                double h = (-0.5 + (double)r / s->stacks) * s->length;
                for (int i = 0; i < 3; i++) {
                    n[i] = cos(phi) * w[i] + sin(phi) * u[i];
                    p[i] = s->radius * n[i] + h * a[i];
                }
            } else {
                double theta = s->theta_max_deg * M_PI / 180.0 * r / s->stacks;
                double phi = 2.0 * M_PI * c / s->slices;
                for (int i = 0; i < 3; i++) {
                    n[i] = cos(theta) * a[i] + sin(theta) * (cos(phi) * u[i] + sin(phi) * w[i]);
                    p[i] = s->radius * n[i];
                }
            }
            int k = vertex_index(s, cyl, r, c);
            for (int i = 0; i < 3; i++) {
                m->pos[k][i] = snap(p[i] + s->center[i]);
                m->nrm[k][i] = snap(n[i]);
            }
        }
    }
    m->triangle_count = 0;
    for (int r = 0; r < s->stacks; r++) {
        for (int c = 0; c < s->slices; c++) {
            int i00 = vertex_index(s, cyl, r, c), i01 = vertex_index(s, cyl, r, c + 1);
            int i10 = vertex_index(s, cyl, r + 1, c), i11 = vertex_index(s, cyl, r + 1, c + 1);
            /* Counter-clockwise seen from outside. cut_sphere: rows go from the pole
             * down, columns around the axis counter-clockwise seen from the pole.
             * cylinder: rows go along +axis, columns with phi from w toward u. */
            int t[2][3];
            if (cyl) {
                int t0[3] = {i00, i11, i01}, t1[3] = {i00, i10, i11};
                memcpy(t[0], t0, sizeof t0); memcpy(t[1], t1, sizeof t1);
            } else {
                int t0[3] = {i00, i10, i11}, t1[3] = {i00, i11, i01};
                memcpy(t[0], t0, sizeof t0); memcpy(t[1], t1, sizeof t1);
            }
            for (int q = 0; q < 2; q++) {
                /* Skip the degenerate triangles at the pole. */
                const float *A = m->pos[t[q][0]], *B = m->pos[t[q][1]], *C = m->pos[t[q][2]];
                double e1[3], e2[3], cr[3];
                for (int i = 0; i < 3; i++) { e1[i] = B[i] - A[i]; e2[i] = C[i] - A[i]; }
                cross3(e1, e2, cr);
                double area2 = sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
                if (area2 < 1e-9) continue;
                /* Check the winding agrees with the normals (outside = front). */
                double ns[3];
                for (int i = 0; i < 3; i++)
                    ns[i] = m->nrm[t[q][0]][i] + m->nrm[t[q][1]][i] + m->nrm[t[q][2]][i];
                if (cr[0] * ns[0] + cr[1] * ns[1] + cr[2] * ns[2] < 0) die("internal: winding", NULL);
                if (s->flip_winding) { int k = t[q][1]; t[q][1] = t[q][2]; t[q][2] = k; }
                memcpy(m->tri[m->triangle_count++], t[q], sizeof t[q]);
            }
        }
    }
}

/* ----------------------------------------------------------------- matrices ---- */

/* Column-major 4x4, as glLoadMatrixf wants. Same basis as Specula's camera:
 * forward = normalize(target - eye), right = normalize(forward x up), up' = right x forward. */
static void look_at(const Scene *s, float out[16]) {
    double f[3], up[3] = {s->up[0], s->up[1], s->up[2]}, r[3], u[3];
    for (int i = 0; i < 3; i++) f[i] = (double)s->target[i] - s->eye[i];
    normalize3(f);
    cross3(f, up, r); normalize3(r);
    cross3(r, f, u);
    double e[3] = {s->eye[0], s->eye[1], s->eye[2]};
    double m[16] = {
        r[0], u[0], -f[0], 0,
        r[1], u[1], -f[1], 0,
        r[2], u[2], -f[2], 0,
        -(r[0] * e[0] + r[1] * e[1] + r[2] * e[2]),
        -(u[0] * e[0] + u[1] * e[1] + u[2] * e[2]),
        (f[0] * e[0] + f[1] * e[1] + f[2] * e[2]), 1};
    for (int i = 0; i < 16; i++) out[i] = (float)m[i];
}

/* ----------------------------------------------------------------------- PNG ---- */

static uint32_t crc_table[256];

static void crc_init(void) {
    for (uint32_t n = 0; n < 256; n++) {
        uint32_t c = n;
        for (int k = 0; k < 8; k++) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
        crc_table[n] = c;
    }
}

static uint32_t crc_update(uint32_t crc, const unsigned char *buf, size_t len) {
    for (size_t i = 0; i < len; i++) crc = crc_table[(crc ^ buf[i]) & 0xff] ^ (crc >> 8);
    return crc;
}

static void put32(unsigned char *p, uint32_t v) {
    p[0] = v >> 24; p[1] = v >> 16; p[2] = v >> 8; p[3] = v;
}

static void chunk(FILE *f, const char *type, const unsigned char *data, uint32_t len) {
    unsigned char b[4];
    put32(b, len); fwrite(b, 1, 4, f);
    fwrite(type, 1, 4, f);
    if (len) fwrite(data, 1, len, f);
    uint32_t crc = crc_update(0xffffffffu, (const unsigned char *)type, 4);
    crc = crc_update(crc, data, len) ^ 0xffffffffu;
    put32(b, crc); fwrite(b, 1, 4, f);
}

/* 8-bit RGB, top row first, zlib "stored" blocks (no compression, no zlib needed). */
static void write_png(const char *path, int w, int h, const unsigned char *rgb) {
    size_t raw_len = (size_t)h * (1 + 3 * (size_t)w);
    unsigned char *raw = malloc(raw_len);
    for (int y = 0; y < h; y++) {
        raw[y * (1 + 3 * (size_t)w)] = 0;
        memcpy(raw + y * (1 + 3 * (size_t)w) + 1, rgb + (size_t)y * w * 3, 3 * (size_t)w);
    }
    size_t blocks = (raw_len + 65534) / 65535;
    size_t z_len = 2 + raw_len + 5 * blocks + 4;
    unsigned char *z = malloc(z_len), *p = z;
    *p++ = 0x78; *p++ = 0x01;
    uint32_t s1 = 1, s2 = 0;
    for (size_t off = 0; off < raw_len; off += 65535) {
        size_t n = raw_len - off < 65535 ? raw_len - off : 65535;
        *p++ = off + n == raw_len ? 1 : 0;
        *p++ = n & 0xff; *p++ = n >> 8;
        *p++ = ~n & 0xff; *p++ = (~n >> 8) & 0xff;
        memcpy(p, raw + off, n); p += n;
        for (size_t i = 0; i < n; i++) { s1 = (s1 + raw[off + i]) % 65521; s2 = (s2 + s1) % 65521; }
    }
    put32(p, (s2 << 16) | s1); p += 4;
    FILE *f = fopen(path, "wb");
    if (!f) die("cannot write", path);
    static const unsigned char sig[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    fwrite(sig, 1, 8, f);
    unsigned char ihdr[13];
    put32(ihdr, w); put32(ihdr + 4, h);
    ihdr[8] = 8; ihdr[9] = 2; ihdr[10] = 0; ihdr[11] = 0; ihdr[12] = 0;
    chunk(f, "IHDR", ihdr, 13);
    chunk(f, "IDAT", z, (uint32_t)(p - z));
    chunk(f, "IEND", NULL, 0);
    fclose(f);
    free(raw); free(z);
}

/* ---------------------------------------------------------------- TOML out ---- */

static void tvec(FILE *f, const char *key, const float *v, int n) {
    fprintf(f, "%s = [", key);
    for (int i = 0; i < n; i++) fprintf(f, "%s%.9g", i ? ", " : "", v[i]);
    fprintf(f, "]\n");
}

static void write_toml(const char *path, const Scene *s, const Mesh *m, int lv, int ts, int keys) {
    FILE *f = fopen(path, "w");
    if (!f) die("cannot write", path);
    fprintf(f, "# Written by tests/gl_oracle/gl_reference.c; the same scene it renders with OpenGL.\n");
    fprintf(f, "[camera]\n");
    tvec(f, "eye", s->eye, 3); tvec(f, "target", s->target, 3); tvec(f, "up", s->up, 3);
    fprintf(f, "fov_y_deg = %.9g\nwidth = %d\nheight = %d\n\n", s->fov_y, s->width, s->height);
    fprintf(f, "[render]\nshading = \"gouraud\"\nspecular_model = \"blinn\"\n");
    tvec(f, "global_ambient", s->global_ambient, 3);
    fprintf(f, "background = [0.0, 0.0, 0.0]\nshadows = false\nsrgb = false\nmax_depth = 0\n");
    if (keys)
        fprintf(f, "local_viewer = %s\ntwo_side = %s\n", lv ? "true" : "false", ts ? "true" : "false");
    else
        fprintf(f, "# local_viewer = %s, two_side = %s: keys left out (--toml-keys 0)\n",
                lv ? "true" : "false", ts ? "true" : "false");
    fprintf(f, "\n[[material]]\nname = \"m\"\n");
    tvec(f, "ambient", s->m_ambient, 3); tvec(f, "diffuse", s->m_diffuse, 3);
    tvec(f, "specular", s->m_specular, 3); tvec(f, "emission", s->m_emission, 3);
    fprintf(f, "shininess = %.9g\n", s->m_shininess);
    for (int i = 0; i < s->light_count; i++) {
        const Light *l = &s->lights[i];
        fprintf(f, "\n[[light]]\n");
        tvec(f, "position", l->position, 4);
        tvec(f, "ambient", l->ambient, 3); tvec(f, "diffuse", l->diffuse, 3);
        tvec(f, "specular", l->specular, 3);
        if (l->position[3] != 0) {
            tvec(f, "spot_direction", l->spot_direction, 3);
            fprintf(f, "spot_cutoff = %.9g\nspot_exponent = %.9g\n", l->spot_cutoff, l->spot_exponent);
            fprintf(f, "constant_attenuation = %.9g\nlinear_attenuation = %.9g\nquadratic_attenuation = %.9g\n",
                    l->kc, l->kl, l->kq);
        }
    }
    fprintf(f, "\n[[mesh]]\nmaterial = \"m\"\nshading = \"gouraud\"\npositions = [\n");
    for (int i = 0; i < m->vertex_count; i++)
        fprintf(f, "  [%.9g, %.9g, %.9g],\n", m->pos[i][0], m->pos[i][1], m->pos[i][2]);
    fprintf(f, "]\nnormals = [\n");
    for (int i = 0; i < m->vertex_count; i++)
        fprintf(f, "  [%.9g, %.9g, %.9g],\n", m->nrm[i][0], m->nrm[i][1], m->nrm[i][2]);
    fprintf(f, "]\nindices = [\n");
    for (int i = 0; i < m->triangle_count; i++)
        fprintf(f, "  [%d, %d, %d],\n", m->tri[i][0], m->tri[i][1], m->tri[i][2]);
    fprintf(f, "]\n");
    fclose(f);
}

/* ----------------------------------------------- the model, for diagnostics ---- */

/* OpenGL's vertex colour (before clamping) in world space, in double: how far above 1 the
 * vertices go tells where GL's per-vertex clamp matters. */
static void gl_model(const Scene *s, const float *pf, const float *nf, int lv, double out[3]) {
    double p[3] = {pf[0], pf[1], pf[2]}, n[3] = {nf[0], nf[1], nf[2]};
    normalize3(n);
    double v[3];
    if (lv) { for (int i = 0; i < 3; i++) v[i] = s->eye[i] - p[i]; }
    else { for (int i = 0; i < 3; i++) v[i] = (double)s->eye[i] - s->target[i]; }
    normalize3(v);
    for (int c = 0; c < 3; c++) out[c] = s->m_emission[c] + s->m_ambient[c] * s->global_ambient[c];
    for (int i = 0; i < s->light_count; i++) {
        const Light *l = &s->lights[i];
        double L[3], factor = 1;
        if (l->position[3] == 0) {
            for (int k = 0; k < 3; k++) L[k] = l->position[k];
            normalize3(L);
        } else {
            for (int k = 0; k < 3; k++) L[k] = l->position[k] / l->position[3] - p[k];
            double d = sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2]);
            for (int k = 0; k < 3; k++) L[k] /= d;
            factor = 1.0 / (l->kc + l->kl * d + l->kq * d * d);
            if (l->spot_cutoff != 180) {
                double cs = -(L[0] * l->spot_direction[0] + L[1] * l->spot_direction[1] + L[2] * l->spot_direction[2]);
                factor *= cs < cos(l->spot_cutoff * M_PI / 180) ? 0 : pow(cs > 0 ? cs : 0, l->spot_exponent);
            }
        }
        double ndl = n[0] * L[0] + n[1] * L[1] + n[2] * L[2];
        double h[3] = {L[0] + v[0], L[1] + v[1], L[2] + v[2]};
        normalize3(h);
        double ndh = n[0] * h[0] + n[1] * h[1] + n[2] * h[2];
        double spec = ndl > 0 ? (s->m_shininess == 0 ? 1 : (ndh > 0 ? pow(ndh, s->m_shininess) : 0)) : 0;
        for (int c = 0; c < 3; c++)
            out[c] += factor * (s->m_ambient[c] * l->ambient[c] +
                                (ndl > 0 ? ndl : 0) * s->m_diffuse[c] * l->diffuse[c] +
                                spec * s->m_specular[c] * l->specular[c]);
    }
}

/* ---------------------------------------------------------------------- main ---- */

static void draw_mesh(const Mesh *m, int ids) {
    glBegin(GL_TRIANGLES);
    for (int t = 0; t < m->triangle_count; t++) {
        if (ids) {
            unsigned id = (unsigned)t + 1;
            glColor3ub(id & 0xff, (id >> 8) & 0xff, (id >> 16) & 0xff);
        }
        for (int k = 0; k < 3; k++) {
            int i = m->tri[t][k];
            glNormal3fv(m->nrm[i]);
            glVertex3fv(m->pos[i]);
        }
    }
    glEnd();
}

static unsigned read_id(const unsigned char *rgba, int w, int x, int y) {
    const unsigned char *p = rgba + 4 * ((size_t)y * w + x);
    return p[0] | (p[1] << 8) | (p[2] << 16);
}

int main(int argc, char **argv) {
    if (argc < 2) die("usage: gl_reference SCENE.txt --local-viewer 0|1 --two-side 0|1 [--png F] [--mask F] [--toml F] [--toml-keys 0|1] [--separate-specular 0|1]", NULL);
    const char *scene_path = argv[1], *png = "gl.png", *mask_path = NULL, *toml = NULL;
    int lv = 1, ts = 1, keys = 1, separate = 0, clamp_vertex = 1, cw = 0;
    for (int i = 2; i < argc; i++) {
        if (i + 1 >= argc) die("missing value for", argv[i]);
        const char *v = argv[++i];
        if (!strcmp(argv[i - 1], "--local-viewer")) lv = atoi(v);
        else if (!strcmp(argv[i - 1], "--two-side")) ts = atoi(v);
        else if (!strcmp(argv[i - 1], "--png")) png = v;
        else if (!strcmp(argv[i - 1], "--mask")) mask_path = v;
        else if (!strcmp(argv[i - 1], "--toml")) toml = v;
        else if (!strcmp(argv[i - 1], "--toml-keys")) keys = atoi(v);
        else if (!strcmp(argv[i - 1], "--separate-specular")) separate = atoi(v);
        else if (!strcmp(argv[i - 1], "--clamp-vertex")) clamp_vertex = atoi(v);
        else if (!strcmp(argv[i - 1], "--front-face")) {
            if (strcmp(v, "ccw") && strcmp(v, "cw")) die("--front-face takes ccw or cw", v);
            cw = !strcmp(v, "cw");
        }
        else die("unknown option", argv[i - 1]);
    }
    Scene s;
    read_scene(scene_path, &s);
    Mesh m;
    build_mesh(&s, &m);
    if (toml) write_toml(toml, &s, &m, lv, ts, keys);

    int W = s.width, H = s.height;
    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!ctx) die("OSMesaCreateContextExt failed", NULL);
    unsigned char *buf = calloc((size_t)W * H, 4);
    if (!OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, W, H)) die("OSMesaMakeCurrent failed", NULL);
    fprintf(stderr, "GL_RENDERER: %s; GL_VERSION: %s\n", glGetString(GL_RENDERER), glGetString(GL_VERSION));

    glViewport(0, 0, W, H);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    double top = s.znear * tan(0.5 * s.fov_y * M_PI / 180.0), right = top * W / (double)H;
    glFrustum(-right, right, -top, top, s.znear, s.zfar);
    glMatrixMode(GL_MODELVIEW);
    float view[16];
    look_at(&s, view);
    glLoadMatrixf(view); /* the mesh is in world coordinates: modelview = view */

    glDisable(GL_DITHER);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glFrontFace(cw ? GL_CW : GL_CCW);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glClearColor(0, 0, 0, 1);

    /* --- pass 1: triangle ids of every visible pixel, and of front faces only --- */
    unsigned char *ids_all = malloc((size_t)W * H * 4), *ids_front = malloc((size_t)W * H * 4);
    glDisable(GL_LIGHTING);
    glShadeModel(GL_FLAT);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    draw_mesh(&m, 1);
    glFinish();
    memcpy(ids_all, buf, (size_t)W * H * 4);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    draw_mesh(&m, 1);
    glFinish();
    memcpy(ids_front, buf, (size_t)W * H * 4);
    glDisable(GL_CULL_FACE);

    /* --- pass 2: the lit image --- */
    glEnable(GL_LIGHTING);
    glEnable(GL_NORMALIZE);
    glShadeModel(GL_SMOOTH);
    if (!clamp_vertex) glClampColor(GL_CLAMP_VERTEX_COLOR, GL_FALSE);
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, (float[]){s.global_ambient[0], s.global_ambient[1], s.global_ambient[2], 1});
    glLightModeli(GL_LIGHT_MODEL_LOCAL_VIEWER, lv ? GL_TRUE : GL_FALSE);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, ts ? GL_TRUE : GL_FALSE);
    glLightModeli(GL_LIGHT_MODEL_COLOR_CONTROL, separate ? GL_SEPARATE_SPECULAR_COLOR : GL_SINGLE_COLOR);
    glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT, (float[]){s.m_ambient[0], s.m_ambient[1], s.m_ambient[2], 1});
    glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, (float[]){s.m_diffuse[0], s.m_diffuse[1], s.m_diffuse[2], 1});
    glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, (float[]){s.m_specular[0], s.m_specular[1], s.m_specular[2], 1});
    glMaterialfv(GL_FRONT_AND_BACK, GL_EMISSION, (float[]){s.m_emission[0], s.m_emission[1], s.m_emission[2], 1});
    glMaterialf(GL_FRONT_AND_BACK, GL_SHININESS, s.m_shininess);
    for (int i = 0; i < s.light_count; i++) {
        const Light *l = &s.lights[i];
        GLenum L = GL_LIGHT0 + i;
        glEnable(L);
        /* Set while the modelview is the view matrix: positions and the spot direction
         * are given in world coordinates, as Specula takes them. */
        glLightfv(L, GL_POSITION, l->position);
        glLightfv(L, GL_AMBIENT, (float[]){l->ambient[0], l->ambient[1], l->ambient[2], 1});
        glLightfv(L, GL_DIFFUSE, (float[]){l->diffuse[0], l->diffuse[1], l->diffuse[2], 1});
        glLightfv(L, GL_SPECULAR, (float[]){l->specular[0], l->specular[1], l->specular[2], 1});
        glLightfv(L, GL_SPOT_DIRECTION, l->spot_direction);
        glLightf(L, GL_SPOT_CUTOFF, l->spot_cutoff);
        glLightf(L, GL_SPOT_EXPONENT, l->spot_exponent);
        glLightf(L, GL_CONSTANT_ATTENUATION, l->kc);
        glLightf(L, GL_LINEAR_ATTENUATION, l->kl);
        glLightf(L, GL_QUADRATIC_ATTENUATION, l->kq);
    }
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    draw_mesh(&m, 0);
    glFinish();
    GLenum err = glGetError();
    if (err != GL_NO_ERROR) { fprintf(stderr, "GL error 0x%x\n", err); return 2; }

    /* OSMesa's row 0 is the bottom row; PNG's is the top. */
    unsigned char *rgb = malloc((size_t)W * H * 3);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            for (int c = 0; c < 3; c++)
                rgb[3 * ((size_t)y * W + x) + c] = buf[4 * ((size_t)(H - 1 - y) * W + x) + c];
    crc_init();
    write_png(png, W, H, rgb);

    if (mask_path) {
        /* Triangles sharing a vertex: adjacency by vertex. */
        unsigned char *mask = calloc((size_t)W * H, 3);
        int interior = 0;
        for (int y = 1; y < H - 1; y++) {
            for (int x = 1; x < W - 1; x++) {
                unsigned c = read_id(ids_all, W, x, y);
                if (!c) continue;
                int facing = read_id(ids_front, W, x, y) == c;
                const int *tc = m.tri[c - 1];
                int ok = 1;
                for (int dy = -1; dy <= 1 && ok; dy++) {
                    for (int dx = -1; dx <= 1 && ok; dx++) {
                        unsigned q = read_id(ids_all, W, x + dx, y + dy);
                        if (!q || (read_id(ids_front, W, x + dx, y + dy) == q) != facing) { ok = 0; break; }
                        if (q == c) continue;
                        const int *tq = m.tri[q - 1];
                        int shared = 0;
                        for (int i = 0; i < 3; i++)
                            for (int j = 0; j < 3; j++) shared |= tc[i] == tq[j];
                        ok = shared;
                    }
                }
                if (ok) {
                    size_t o = 3 * ((size_t)(H - 1 - y) * W + x);
                    mask[o] = mask[o + 1] = mask[o + 2] = facing ? 255 : 128;
                    interior++;
                }
            }
        }
        write_png(mask_path, W, H, mask);
        free(mask);
        fprintf(stderr, "interior pixels (GL's side): %d\n", interior);
    }

    /* Vertices whose unclamped colour exceeds 1 (front: as given; back: normal flipped). */
    int over[2] = {0, 0};
    double worst[2] = {0, 0};
    for (int i = 0; i < m.vertex_count; i++) {
        for (int side = 0; side < 2; side++) {
            float n[3] = {m.nrm[i][0], m.nrm[i][1], m.nrm[i][2]};
            if (side) { n[0] = -n[0]; n[1] = -n[1]; n[2] = -n[2]; }
            double col[3];
            gl_model(&s, m.pos[i], n, lv, col);
            double mx = fmax(col[0], fmax(col[1], col[2]));
            if (mx > 1.0) over[side]++;
            if (mx > worst[side]) worst[side] = mx;
        }
    }
    fprintf(stderr, "vertices %d, triangles %d; vertex colours above 1: front %d (max %.3f), back %d (max %.3f)\n",
            m.vertex_count, m.triangle_count, over[0], worst[0], over[1], worst[1]);

    OSMesaDestroyContext(ctx);
    return 0;
}
