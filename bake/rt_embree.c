/* Embree 3 behind rt.h. One device and one committed scene per lux_rt; queries use
 * rtcOccluded1 / rtcIntersect1 with a fresh context each, which Embree allows from any
 * thread. RTC_SCENE_FLAG_ROBUST keeps rays that graze shared edges from slipping through. */
#include "rt.h"

#include <embree3/rtcore.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct rt_embree {
    RTCDevice dev;
    RTCScene scene;
} rt_embree;

static int emb_occluded(void *impl, const float from[3], const float to[3])
{
    rt_embree *e = impl;
    float d[3] = {to[0] - from[0], to[1] - from[1], to[2] - from[2]};
    float len = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(len > 0))
        return 0;
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    struct RTCRay r;
    r.org_x = from[0]; r.org_y = from[1]; r.org_z = from[2];
    r.dir_x = d[0] / len; r.dir_y = d[1] / len; r.dir_z = d[2] / len;
    r.tnear = 0.0f;
    r.tfar = len * (1.0f - 1e-4f); /* do not count the target's own surface */
    r.time = 0.0f;
    r.mask = 0xFFFFFFFFu;
    r.id = 0;
    r.flags = 0;
    rtcOccluded1(e->scene, &ctx, &r);
    return r.tfar < 0.0f; /* Embree sets tfar = -inf on a hit */
}

static int emb_intersect(void *impl, const float org[3], const float dir[3], float tmax,
                         float *t, uint32_t *tri)
{
    rt_embree *e = impl;
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    struct RTCRayHit rh;
    rh.ray.org_x = org[0]; rh.ray.org_y = org[1]; rh.ray.org_z = org[2];
    rh.ray.dir_x = dir[0]; rh.ray.dir_y = dir[1]; rh.ray.dir_z = dir[2];
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = tmax;
    rh.ray.time = 0.0f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(e->scene, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
        return 0;
    *t = rh.ray.tfar;
    *tri = rh.hit.primID;
    return 1;
}

static void emb_destroy(void *impl)
{
    rt_embree *e = impl;
    if (e == NULL)
        return;
    if (e->scene)
        rtcReleaseScene(e->scene);
    if (e->dev)
        rtcReleaseDevice(e->dev);
    free(e);
}

static const rt_ops embree_ops = {emb_occluded, emb_intersect, emb_destroy};

void rt_destroy(lux_rt *rt)
{
    if (rt->ops != NULL)
        rt->ops->destroy(rt->impl);
    rt->ops = NULL;
    rt->impl = NULL;
}

lux_status rt_embree_create(const float *verts, uint32_t nverts, const uint32_t *tris,
                            uint32_t ntris, lux_rt *rt, lux_diag *d)
{
    rt->ops = NULL;
    rt->impl = NULL;
    if (ntris == 0 || nverts == 0)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "no triangles to trace");
    rt_embree *e = calloc(1, sizeof *e);
    if (e == NULL)
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory");
    e->dev = rtcNewDevice("verbose=0");
    if (e->dev == NULL) {
        free(e);
        return lux_diag_set(d, LUX_EIO, 0, NULL, "Embree: cannot create a device");
    }
    e->scene = rtcNewScene(e->dev);
    rtcSetSceneFlags(e->scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(e->scene, RTC_BUILD_QUALITY_HIGH);
    RTCGeometry g = rtcNewGeometry(e->dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *vb = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                        3 * sizeof(float), nverts);
    unsigned *ib = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                           3 * sizeof(unsigned), ntris);
    if (vb == NULL || ib == NULL) {
        rtcReleaseGeometry(g);
        emb_destroy(e);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "Embree: cannot allocate buffers");
    }
    memcpy(vb, verts, (size_t)nverts * 3 * sizeof(float));
    memcpy(ib, tris, (size_t)ntris * 3 * sizeof(unsigned));
    rtcCommitGeometry(g);
    rtcAttachGeometry(e->scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(e->scene);
    if (rtcGetDeviceError(e->dev) != RTC_ERROR_NONE) {
        emb_destroy(e);
        return lux_diag_set(d, LUX_EIO, 0, NULL, "Embree: scene build failed");
    }
    rt->ops = &embree_ops;
    rt->impl = e;
    return LUX_OK;
}
