/* Model import with assimp: see import.h. Surfaces are keyed by (material, group) so
 * targets can select either name; triangles keep the index of their surface. */
#include "import.h"
#include "hygiene.h"

#include "geom.h"
#include "../core/photo.h"

#include <assimp/cimport.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

void bake_warn(const bake_log *log, const char *fmt, ...)
{
    if (log == NULL || log->warn == NULL)
        return;
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    log->warn(log->ctx, msg);
}

typedef struct builder {
    bake_mesh *m;
    uint32_t vcap, tcap, tscap, scap;
    const struct aiScene *sc;
    lux_status st;
    lux_diag *d;
} builder;

static int grow(void **p, uint32_t *cap, uint32_t need, size_t elem)
{
    if (need <= *cap)
        return 1;
    uint32_t n = *cap ? *cap : 64;
    while (n < need) {
        if (n > UINT32_MAX / 2)
            return 0;
        n *= 2;
    }
    void *q = realloc(*p, (size_t)n * elem);
    if (q == NULL)
        return 0;
    *p = q;
    *cap = n;
    return 1;
}

static void copy_name(char dst[LUX_NAME_MAX], const char *src)
{
    size_t n = strlen(src);
    if (n > LUX_NAME_MAX - 1)
        n = LUX_NAME_MAX - 1; /* longer model names are cut, as the runtime stores them */
    memcpy(dst, src, n);
    dst[n] = '\0';
}

static uint32_t surface_of(builder *b, const char *mat, const char *group, const float kd[3],
                           const float ke[3])
{
    bake_mesh *m = b->m;
    for (uint32_t i = 0; i < m->nsurfaces; i++)
        if (strcmp(m->surfaces[i].material, mat) == 0 && strcmp(m->surfaces[i].group, group) == 0)
            return i;
    uint32_t cap = b->scap;
    if (!grow((void **)&m->surfaces, &cap, m->nsurfaces + 1, sizeof(lux_surface)))
        return UINT32_MAX;
    b->scap = cap;
    lux_surface *s = &m->surfaces[m->nsurfaces];
    memset(s, 0, sizeof *s);
    copy_name(s->material, mat);
    copy_name(s->group, group);
    for (int k = 0; k < 3; k++)
        s->rho[k] = kd[k];
    if (!grow((void **)&m->emit_rgb, &m->emit_cap, m->nsurfaces + 1, 3 * sizeof(float)))
        return UINT32_MAX;
    float *e = &m->emit_rgb[3 * (size_t)m->nsurfaces];
    for (int k = 0; k < 3; k++)
        e[k] = isfinite(ke[k]) && ke[k] > 0 ? ke[k] : 0.0f;
    s->emit = (float)lux_luma_f(e); /* Rec. 709 luminance */
    return m->nsurfaces++;
}

static void mat_info(const struct aiMaterial *am, char name[LUX_NAME_MAX], float kd[3],
                     float ke[3])
{
    struct aiColor4D e;
    ke[0] = ke[1] = ke[2] = 0.0f; /* emission: MTL Ke, glTF emissiveFactor */
    if (aiGetMaterialColor(am, AI_MATKEY_COLOR_EMISSIVE, &e) == aiReturn_SUCCESS) {
        ke[0] = e.r; ke[1] = e.g; ke[2] = e.b;
    }
    struct aiString s;
    if (aiGetMaterialString(am, AI_MATKEY_NAME, &s) == aiReturn_SUCCESS && s.length > 0)
        copy_name(name, s.data);
    else
        copy_name(name, "default");
    struct aiColor4D c;
    if (aiGetMaterialColor(am, AI_MATKEY_COLOR_DIFFUSE, &c) == aiReturn_SUCCESS) {
        kd[0] = c.r; kd[1] = c.g; kd[2] = c.b;
    } else {
        kd[0] = kd[1] = kd[2] = 0.5f;
    }
}

static void add_mesh(builder *b, const struct aiMesh *me, const struct aiMatrix4x4 *t,
                     double unit, const char *group)
{
    bake_mesh *m = b->m;
    char mname[LUX_NAME_MAX], gname[LUX_NAME_MAX];
    float kd[3], ke[3];
    mat_info(b->sc->mMaterials[me->mMaterialIndex], mname, kd, ke);
    copy_name(gname, group);
    uint32_t surf = surface_of(b, mname, gname, kd, ke);
    if (surf == UINT32_MAX || !grow((void **)&m->verts, &b->vcap, m->nverts + me->mNumVertices,
                                    3 * sizeof(float))) {
        b->st = lux_diag_set(b->d, LUX_ENOMEM, 0, NULL, "out of memory");
        return;
    }
    /* vcap counts vertices: grow used 3 floats per element */
    uint32_t base = m->nverts;
    for (uint32_t i = 0; i < me->mNumVertices; i++) {
        const struct aiVector3D *v = &me->mVertices[i];
        double x = t->a1 * v->x + t->a2 * v->y + t->a3 * v->z + t->a4;
        double y = t->b1 * v->x + t->b2 * v->y + t->b3 * v->z + t->b4;
        double z = t->c1 * v->x + t->c2 * v->y + t->c3 * v->z + t->c4;
        if (!isfinite(x) || !isfinite(y) || !isfinite(z)) {
            b->st = lux_diag_set(b->d, LUX_EFORMAT, 0, NULL,
                                 "vertex %u of mesh '%s' is not a finite number", i,
                                 me->mName.data);
            return;
        }
        float *o = &m->verts[3 * (size_t)(base + i)];
        o[0] = (float)(x * unit);
        o[1] = (float)(y * unit);
        o[2] = (float)(z * unit);
    }
    m->nverts += me->mNumVertices;
    for (uint32_t f = 0; f < me->mNumFaces; f++) {
        const struct aiFace *fa = &me->mFaces[f];
        if (fa->mNumIndices != 3)
            continue; /* points and lines carry no area */
        const float *p0 = &m->verts[3 * (size_t)(base + fa->mIndices[0])];
        const float *p1 = &m->verts[3 * (size_t)(base + fa->mIndices[1])];
        const float *p2 = &m->verts[3 * (size_t)(base + fa->mIndices[2])];
        double nrm[3];
        double area = geom_tri_normal(p0, p1, p2, nrm);
        if (!(area > 1e-12)) {
            m->n_degenerate++;
            continue;
        }
        if (!grow((void **)&m->tris, &b->tcap, m->ntris + 1, 3 * sizeof(uint32_t)) ||
            !grow((void **)&m->tri_surface, &b->tscap, m->ntris + 1, sizeof(uint32_t))) {
            b->st = lux_diag_set(b->d, LUX_ENOMEM, 0, NULL, "out of memory");
            return;
        }
        for (int k = 0; k < 3; k++)
            m->tris[3 * (size_t)m->ntris + (size_t)k] = base + fa->mIndices[k];
        m->tri_surface[m->ntris++] = surf;
        m->surfaces[surf].area += (float)area;
    }
}

static void walk(builder *b, const struct aiNode *n, struct aiMatrix4x4 parent, double unit,
                 int depth)
{
    if (b->st != LUX_OK || depth > 256)
        return;
    struct aiMatrix4x4 t = parent;
    aiMultiplyMatrix4(&t, &n->mTransformation);
    const char *group = depth == 0 ? "" : n->mName.data;
    for (unsigned i = 0; i < n->mNumMeshes && b->st == LUX_OK; i++) {
        const struct aiMesh *me = b->sc->mMeshes[n->mMeshes[i]];
        const char *g = group[0] ? group : me->mName.data;
        add_mesh(b, me, &t, unit, g);
    }
    for (unsigned i = 0; i < n->mNumChildren; i++)
        walk(b, n->mChildren[i], t, unit, depth + 1);
}

static int ends_with_ci(const char *s, const char *suffix)
{
    size_t n = strlen(s), k = strlen(suffix);
    if (n < k)
        return 0;
    for (size_t i = 0; i < k; i++) {
        char a = s[n - k + i], b = suffix[i];
        if (a >= 'A' && a <= 'Z')
            a = (char)(a - 'A' + 'a');
        if (a != b)
            return 0;
    }
    return 1;
}

/* OBJ files: find a vertex line with a non-finite coordinate, for a line-exact error. */
static lux_status obj_prescan(const char *path, lux_diag *d)
{
    if (!ends_with_ci(path, ".obj"))
        return LUX_OK;
    FILE *f = fopen(path, "r");
    if (f == NULL)
        return LUX_OK;
    char line[1024];
    int ln = 0;
    lux_status s = LUX_OK;
    while (s == LUX_OK && fgets(line, sizeof line, f) != NULL) {
        ln++;
        if (line[0] != 'v' || (line[1] != ' ' && line[1] != '\t'))
            continue;
        const char *p = line + 2;
        for (int k = 0; k < 3; k++) {
            char *end;
            double v = strtod(p, &end);
            if (end == p) {
                s = lux_diag_set(d, LUX_EFORMAT, ln, NULL, "vertex needs three coordinates");
                break;
            }
            if (!isfinite(v)) {
                s = lux_diag_set(d, LUX_EFORMAT, ln, NULL, "vertex coordinate is not finite");
                break;
            }
            p = end;
        }
    }
    fclose(f);
    return s;
}

/* assimp's OBJ loader may write progress to stdout; luxbake's stdout carries results, so
 * point fd 1 at /dev/null for the duration of the import. */
static const struct aiScene *quiet_import(const char *path, unsigned flags)
{
    fflush(stdout);
    int saved = dup(1);
    int null = open("/dev/null", O_WRONLY);
    if (saved >= 0 && null >= 0)
        dup2(null, 1);
    const struct aiScene *sc = aiImportFile(path, flags);
    fflush(stdout);
    if (saved >= 0) {
        dup2(saved, 1);
        close(saved);
    }
    if (null >= 0)
        close(null);
    return sc;
}

lux_status import_model(const char *path, double unit_m, bake_mesh *m, lux_diag *d)
{
    memset(m, 0, sizeof *m);
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return lux_diag_set(d, errno == ENOENT ? LUX_ENOENT : LUX_EIO, 0, NULL,
                            "cannot open: %s", strerror(errno));
    fclose(f);
    lux_status s = obj_prescan(path, d);
    if (s != LUX_OK)
        return s;
    const struct aiScene *sc =
        quiet_import(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                               aiProcess_SortByPType);
    if (sc == NULL || sc->mRootNode == NULL) {
        const char *why = aiGetErrorString();
        if (sc)
            aiReleaseImport(sc);
        return lux_diag_set(d, LUX_EFORMAT, 0, NULL, "the importer refused the model: %s",
                            why && why[0] ? why : "unknown reason");
    }
    builder b;
    memset(&b, 0, sizeof b);
    b.m = m;
    b.sc = sc;
    b.d = d;
    struct aiMatrix4x4 id;
    aiIdentityMatrix4(&id);
    walk(&b, sc->mRootNode, id, unit_m, 0);
    aiReleaseImport(sc);
    if (b.st == LUX_OK && m->ntris == 0)
        b.st = lux_diag_set(d, LUX_EFORMAT, 0, NULL, "the model has no triangles");
    if (b.st != LUX_OK) {
        import_free(m);
        return b.st;
    }
    for (int k = 0; k < 3; k++) {
        m->lo[k] = INFINITY;
        m->hi[k] = -INFINITY;
    }
    if ((b.st = hyg_drop_duplicates(m, d)) != LUX_OK) {
        import_free(m);
        return b.st;
    }
    for (uint32_t t = 0; t < 3 * m->ntris; t++) {
        const float *v = &m->verts[3 * (size_t)m->tris[t]];
        for (int k = 0; k < 3; k++) {
            m->lo[k] = fminf(m->lo[k], v[k]);
            m->hi[k] = fmaxf(m->hi[k], v[k]);
        }
    }
    return LUX_OK;
}

lux_status import_materials(bake_mesh *m, const venue_cfg *cfg, const bake_log *log,
                            lux_diag *d)
{
    for (int i = 0; i < cfg->nmats; i++) {
        const vcfg_material *vm = &cfg->mats[i];
        int found = 0;
        for (uint32_t s = 0; s < m->nsurfaces; s++)
            if (strcmp(m->surfaces[s].material, vm->name) == 0) {
                for (int k = 0; k < 3 && vm->rho[0] >= 0; k++)
                    m->surfaces[s].rho[k] = vm->rho[k];
                found = 1;
            }
        if (!found)
            return lux_diag_set(d, LUX_EINVAL, vm->line, NULL,
                                "material %s is not in the model", vm->name);
    }
    for (uint32_t s = 0; s < m->nsurfaces; s++) {
        lux_surface *su = &m->surfaces[s];
        int clamped = 0;
        for (int k = 0; k < 3; k++) {
            if (!(su->rho[k] >= 0.0f))
                su->rho[k] = 0.0f; /* negative or NaN Kd: black */
            if (su->rho[k] > 0.99f) {
                su->rho[k] = 0.99f;
                clamped = 1;
            }
        }
        if (clamped) {
            int seen = 0; /* warn once per material, not per group */
            for (uint32_t q = 0; q < s; q++)
                if (strcmp(m->surfaces[q].material, su->material) == 0)
                    seen = 1;
            if (!seen)
                bake_warn(log, "material %s: reflectance from the model is 0.99 or more; "
                               "clamped to 0.99", su->material);
        }
    }
    return LUX_OK;
}

void import_free(bake_mesh *m)
{
    free(m->verts);
    free(m->tris);
    free(m->tri_surface);
    free(m->surfaces);
    free(m->emit_rgb);
    free(m->tri_part);
    memset(m, 0, sizeof *m);
}
