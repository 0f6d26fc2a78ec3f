// Bullet behind the plain C interface of core/physics.h.
//
// Bullet is built in float; the C side is double. Values are validated in
// double, converted once at the boundary, and results are converted back
// and recomputed in double where that is exact (ray hit points).
// Every extern "C" function runs its body through guard(), which turns any
// C++ exception into an ab_err, so none crosses the boundary.

// vecmath.h uses C99 compound literals, which ISO C++ lacks (g++ accepts them).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
extern "C" {
#include "core/arena.h"
#include "core/physics.h"
}
#pragma GCC diagnostic pop

#include <btBulletDynamicsCommon.h>
#include <BulletCollision/CollisionShapes/btEmptyShape.h>
#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>
#include <BulletDynamics/ConstraintSolver/btGeneric6DofSpring2Constraint.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <memory>
#include <new>
#include <vector>

namespace {

// Collision groups (Bullet filter bits). See the header for who meets whom.
enum : int {
    G_STATIC = 1 << 0,
    G_KINEMATIC = 1 << 1,
    G_DYNAMIC = 1 << 2,
    G_QUERY = 1 << 3,
};
const int M_STATIC = G_DYNAMIC | G_QUERY;
const int M_KINEMATIC = G_DYNAMIC | G_QUERY;
const int M_DYNAMIC = G_STATIC | G_KINEMATIC | G_QUERY;

// Character sweeps: at most this many slides per pass.
const int SLIDE_ITERATIONS = 4;
// Penetration recovery pushes per move.
const int RECOVER_ITERATIONS = 4;

inline btVector3 bv(ab_v3 v) { return btVector3(btScalar(v.x), btScalar(v.y), btScalar(v.z)); }
inline ab_v3 av(const btVector3 &v) { return ab_v3{v.x(), v.y(), v.z()}; }
inline btQuaternion bq(ab_quat q)
{
    return btQuaternion(btScalar(q.x), btScalar(q.y), btScalar(q.z), btScalar(q.w));
}
inline ab_quat aq(const btQuaternion &q) { return ab_quat{q.x(), q.y(), q.z(), q.w()}; }

inline ab_v3 v3(double x, double y, double z) { return ab_v3{x, y, z}; }
inline ab_v3 add(ab_v3 a, ab_v3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
inline ab_v3 sub(ab_v3 a, ab_v3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
inline ab_v3 scale(ab_v3 a, double s) { return v3(a.x * s, a.y * s, a.z * s); }
inline double dot(ab_v3 a, ab_v3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline double len(ab_v3 a) { return std::sqrt(dot(a, a)); }
inline ab_v3 cross(ab_v3 a, ab_v3 b)
{
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
inline ab_v3 norm_or(ab_v3 a, ab_v3 fallback)
{
    double l = len(a);
    return l > 1e-12 && std::isfinite(l) ? scale(a, 1.0 / l) : fallback;
}

// A zero quaternion means identity; others are normalised (inputs are
// checked finite before this).
ab_quat quat_in(ab_quat q)
{
    double l2 = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
    if (!(l2 > 1e-24))
        return ab_quat{0, 0, 0, 1};
    double inv = 1.0 / std::sqrt(l2);
    return ab_quat{q.x * inv, q.y * inv, q.z * inv, q.w * inv};
}

btTransform xf(ab_v3 p, ab_quat q) { return btTransform(bq(quat_in(q)), bv(p)); }

// ---------------------------------------------------------------- checks

struct Bad {
}; // thrown by the checks after ab_err is filled; caught by guard()

[[noreturn]] __attribute__((format(printf, 3, 4))) void fail(ab_err *e, ab_errcode code,
                                                              const char *fmt, ...)
{
    char msg[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    ab_err_set(e, code, NULL, 0, 0, "physics: %s", msg);
    throw Bad();
}

// The checks take the caller's value and, for lengths (and speeds and
// accelerations), `unit`, the world's metres per unit: the limits hold in
// metres, where Bullet works, and the messages give them in the caller's
// units.
void need_finite(ab_err *e, const char *what, double v, double unit = 1)
{
    if (!std::isfinite(v))
        fail(e, AB_E_NUMBER, "%s is not a finite number", what);
    if (!(std::fabs(v * unit) <= AB_PHYS_MAX_VALUE))
        fail(e, AB_E_RANGE, "%s is beyond %g", what, AB_PHYS_MAX_VALUE / unit);
}
void need_range(ab_err *e, const char *what, double v, double lo, double hi, double unit = 1)
{
    if (!std::isfinite(v))
        fail(e, AB_E_NUMBER, "%s is not a finite number", what);
    if (!(v * unit >= lo && v * unit <= hi))
        fail(e, AB_E_RANGE, "%s must be in [%g, %g]", what, lo / unit, hi / unit);
}
void need_v3(ab_err *e, const char *what, ab_v3 v, double unit = 1)
{
    need_finite(e, what, v.x, unit);
    need_finite(e, what, v.y, unit);
    need_finite(e, what, v.z, unit);
}
void need_quat(ab_err *e, const char *what, ab_quat q)
{
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) || !std::isfinite(q.w))
        fail(e, AB_E_NUMBER, "%s is not a finite quaternion", what);
    if (std::fabs(q.x) > 1e150 || std::fabs(q.y) > 1e150 || std::fabs(q.z) > 1e150 ||
        std::fabs(q.w) > 1e150)
        fail(e, AB_E_RANGE, "%s is too large to normalise", what);
}
void need_ptr(ab_err *e, const char *what, const void *p)
{
    if (!p)
        fail(e, AB_E_USAGE, "%s is NULL", what);
}

template <class F> bool guard(ab_err *e, F body)
{
    try {
        body();
        return true;
    } catch (const Bad &) {
        return false;
    } catch (const std::bad_alloc &) {
        return ab_err_set(e, AB_E_NOMEM, NULL, 0, 0, "physics: out of memory");
    } catch (...) {
        return ab_err_set(e, AB_E_FAILED, NULL, 0, 0, "physics: internal error");
    }
}

int query_mask(ab_err *e, unsigned mask)
{
    if (mask & ~AB_PHYS_ALL)
        fail(e, AB_E_RANGE, "%s has bits outside AB_PHYS_ALL", "query mask");
    if (mask == 0)
        mask = AB_PHYS_STATIC;
    int m = 0;
    if (mask & AB_PHYS_STATIC)
        m |= G_STATIC;
    if (mask & AB_PHYS_KINEMATIC)
        m |= G_KINEMATIC;
    if (mask & AB_PHYS_DYNAMIC)
        m |= G_DYNAMIC;
    return m;
}

// ---------------------------------------------------------------- objects

struct Object {
    ab_phys_kind kind = AB_PHYS_STATIC;
    int id = 0;
    int handle = -1;
    // Declared so that each member dies before what it points into.
    // Meshes: the copied data behind the Bullet mesh interface.
    std::vector<btScalar> verts;
    std::vector<int> tris;
    std::unique_ptr<btTriangleIndexVertexArray> iface;
    std::unique_ptr<btCollisionShape> shape;
    std::unique_ptr<btCollisionObject> obj; // a btRigidBody for bodies
    // Bodies: shape frame in the body frame (the Bullet body sits at the
    // shape frame, so the centre of mass is the shape centre).
    btTransform local = btTransform::getIdentity();
    bool anchor = false;
    // Kinematic bodies: the pose ab_phys_kinematic_move asked for, which the
    // body reaches at the end of the next step (see World below).
    bool moving = false;
    btTransform target = btTransform::getIdentity();
    std::unique_ptr<btGeneric6DofSpring2Constraint> joint;

    btRigidBody *body() const { return static_cast<btRigidBody *>(obj.get()); }
};

// Bullet's world, but with kinematic bodies that move during a step rather
// than before it. Bullet takes a kinematic body's pose as where it already
// is when the step begins and its velocity (worked out from the last step's
// pose) as the motion still to come: the dynamic bodies meet it there at
// their poses of the step before. A leg carried 6 cm a step by a run was
// 6 cm ahead of the skirt hung from the hips that carried it, too far for a
// contact (Bullet makes them within 2 cm), and the skirt, following the
// hips during the step, sank 1.5 cm into the thigh with no contact to stop
// it. Here a kinematic body starts the step where it was, with the velocity
// that takes it to its target (set by ab_phys_kinematic_move), so contacts
// and joints see one moment and the solver the motion between; the step
// then puts it at the target.
class World : public btDiscreteDynamicsWorld {
  public:
    using btDiscreteDynamicsWorld::btDiscreteDynamicsWorld;
    btScalar step = btScalar(AB_PHYS_STEP_DEFAULT);

  protected:
    // The velocities are the shim's (kinematic_set, ab_phys_step), not
    // Bullet's guess from the last two poses.
    void saveKinematicState(btScalar) override {}
    // A moving kinematic body's box covers its whole move of the step, so
    // the pairs it meets on the way get their contacts (KINEMATIC_REACH).
    void updateAabbs() override
    {
        btDiscreteDynamicsWorld::updateAabbs();
        for (int i = 0; i < m_collisionObjects.size(); i++) {
            btRigidBody *b = btRigidBody::upcast(m_collisionObjects[i]);
            if (!b || !b->isKinematicObject() || !b->getBroadphaseHandle() ||
                (b->getLinearVelocity().isZero() && b->getAngularVelocity().isZero()))
                continue;
            btTransform end;
            btTransformUtil::integrateTransform(b->getWorldTransform(), b->getLinearVelocity(),
                                                b->getAngularVelocity(), step, end);
            btVector3 lo, hi, lo2, hi2;
            b->getCollisionShape()->getAabb(b->getWorldTransform(), lo, hi);
            b->getCollisionShape()->getAabb(end, lo2, hi2);
            lo.setMin(lo2);
            hi.setMax(hi2);
            btVector3 margin(gContactBreakingThreshold, gContactBreakingThreshold,
                             gContactBreakingThreshold);
            m_broadphasePairCache->setAabb(b->getBroadphaseHandle(), lo - margin, hi + margin,
                                           m_dispatcher1);
        }
    }
};

// How near (metres) a kinematic and a dynamic body come before Bullet makes
// a contact between them: one that closes a gap faster than the gap allows
// over a step is stopped at the surface. Bullet's own 0.02 let a thigh a
// run swings 5 cm a step pass into the skirt beside it before any contact
// was made. A kinematic body's bounding box covers its whole move of the
// step (place_kinematic), so every such pair is met.
const double KINEMATIC_REACH = 0.1;

bool kinematic_and_dynamic(const btCollisionObject *a, const btCollisionObject *b)
{
    return (a->isKinematicObject() && !b->isStaticOrKinematicObject()) ||
           (b->isKinematicObject() && !a->isStaticOrKinematicObject());
}

class Dispatcher : public btCollisionDispatcher {
  public:
    using btCollisionDispatcher::btCollisionDispatcher;
    btPersistentManifold *getNewManifold(const btCollisionObject *a,
                                         const btCollisionObject *b) override
    {
        btPersistentManifold *m = btCollisionDispatcher::getNewManifold(a, b);
        if (kinematic_and_dynamic(a, b))
            m->setContactBreakingThreshold(
                btMax(m->getContactBreakingThreshold(), btScalar(KINEMATIC_REACH)));
        return m;
    }
};

} // namespace

// Everything in it is in metres (see ab_phys_world).
struct ab_phys_character {
    ab_phys_world *w = nullptr;
    std::unique_ptr<btCapsuleShape> shape;
    double radius = 0, height = 0, step_h = 0, cos_slope = 0, tan_slope = 0, skin = 0;
    ab_v3 foot{0, 0, 0};
    double vy = 0; // integrated vertical speed while airborne
    ab_phys_character_state st{};
};

// The world works in metres whatever the caller's unit: Bullet's own
// tolerances are absolute lengths made for metre-sized things (GJK stops
// within 0.001, contacts break at 0.02, edges round by the margin), and so
// are this shim's (the default margin and skin), so a scene in centimetres
// met them a hundred times finer and walked differently (a step climbed in
// metres stopped the capsule in centimetres). Every length, speed and
// acceleration is converted once where it comes in, and back where it goes
// out; masses (kg), times and angles are the same in every unit, and
// torques are N m.

struct ab_phys_world {
    std::unique_ptr<btDefaultCollisionConfiguration> config;
    std::unique_ptr<Dispatcher> dispatcher;
    std::unique_ptr<btDbvtBroadphase> broadphase;
    std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
    std::unique_ptr<World> world;
    std::vector<std::unique_ptr<Object>> objects;
    std::vector<std::unique_ptr<ab_phys_character>> characters;
    double step = AB_PHYS_STEP_DEFAULT;
    int up_axis = 1;
    ab_v3 up{0, 1, 0};
    ab_v3 gravity{0, -AB_PHYS_GRAVITY_DEFAULT, 0};
    double margin = AB_PHYS_MARGIN_DEFAULT; // metres
    double unit = 1; // metres per caller unit
    long ticks = 0;
    std::vector<ab_phys_contact> scratch;
    std::vector<std::array<int, 3>> pressed; // per object, for ab_phys_step

    ~ab_phys_world()
    {
        // Constraints, then objects, leave the world before it goes;
        // members then die in reverse order (world before solver etc.).
        if (world) {
            for (auto &o : objects)
                if (o->joint)
                    world->removeConstraint(o->joint.get());
            for (auto it = objects.rbegin(); it != objects.rend(); ++it) {
                Object &o = **it;
                if (o.kind == AB_PHYS_STATIC)
                    world->removeCollisionObject(o.obj.get());
                else
                    world->removeRigidBody(o.body());
            }
        }
        world.reset();
    }
};

namespace {

// Lengths (and speeds, accelerations) between the caller's units and metres.
inline double to_m(const ab_phys_world *w, double v) { return v * w->unit; }
inline ab_v3 to_m(const ab_phys_world *w, ab_v3 v) { return scale(v, w->unit); }
inline double from_m(const ab_phys_world *w, double v) { return v / w->unit; }
inline ab_v3 from_m(const ab_phys_world *w, ab_v3 v)
{
    return v3(v.x / w->unit, v.y / w->unit, v.z / w->unit);
}

ab_phys_contact contact_out(const ab_phys_world *w, ab_phys_contact c)
{
    c.point = from_m(w, c.point);
    c.distance = from_m(w, c.distance);
    return c;
}

Object &object_at(const ab_phys_world *w, int handle, ab_err *e)
{
    if (handle < 0 || handle >= (int)w->objects.size()) {
        char what[64];
        snprintf(what, sizeof what, "handle %d", handle);
        fail(e, AB_E_UNKNOWN, "%s names no object", what);
    }
    return *w->objects[(size_t)handle];
}

Object &body_at(const ab_phys_world *w, int handle, ab_err *e)
{
    Object &o = object_at(w, handle, e);
    if (o.kind == AB_PHYS_STATIC) {
        char what[64];
        snprintf(what, sizeof what, "handle %d", handle);
        fail(e, AB_E_MISMATCH, "%s is a static object, not a body", what);
    }
    return o;
}

void material_in(ab_err *e, const ab_phys_material *m, btCollisionObject *obj)
{
    double f = AB_PHYS_FRICTION_DEFAULT, r = AB_PHYS_RESTITUTION_DEFAULT;
    if (m->set) {
        need_range(e, "friction", m->friction, 0, 100);
        need_range(e, "restitution", m->restitution, 0, 1);
        f = m->friction;
        r = m->restitution;
    }
    obj->setFriction(btScalar(f));
    obj->setRestitution(btScalar(r));
}

void check_material(ab_err *e, const ab_phys_material *m)
{
    if (m->set) {
        need_range(e, "friction", m->friction, 0, 100);
        need_range(e, "restitution", m->restitution, 0, 1);
    }
}

void need_half_extents(ab_err *e, const char *what, ab_v3 h, double unit)
{
    const double axes[3] = {h.x, h.y, h.z};
    for (int k = 0; k < 3; k++) {
        char name[64];
        snprintf(name, sizeof name, "%s.%c", what, "xyz"[k]);
        need_range(e, name, axes[k], AB_PHYS_MIN_SIZE, AB_PHYS_MAX_VALUE, unit);
    }
}

// A caller's shape in metres (checked first).
ab_phys_shape shape_to_m(const ab_phys_world *w, const ab_phys_shape *s)
{
    ab_phys_shape m = *s;
    m.radius = to_m(w, s->radius);
    m.half_height = to_m(w, s->half_height);
    m.half_extents = to_m(w, s->half_extents);
    m.offset = to_m(w, s->offset);
    return m;
}

double box_margin(const ab_phys_world *w, ab_v3 h)
{
    double m = std::min(std::min(h.x, h.y), h.z) * 0.25;
    return std::min(w->margin, m);
}

void check_shape(ab_err *e, const ab_phys_shape *s, bool allow_none, double unit)
{
    need_v3(e, "shape offset", s->offset, unit);
    need_quat(e, "shape rotation", s->rotation);
    switch (s->type) {
    case AB_PHYS_SHAPE_NONE:
        if (!allow_none)
            fail(e, AB_E_RANGE, "%s needs a sphere, capsule or box", "shape");
        break;
    case AB_PHYS_SHAPE_SPHERE:
        need_range(e, "sphere radius", s->radius, AB_PHYS_MIN_SIZE, AB_PHYS_MAX_VALUE, unit);
        break;
    case AB_PHYS_SHAPE_CAPSULE:
        need_range(e, "capsule radius", s->radius, AB_PHYS_MIN_SIZE, AB_PHYS_MAX_VALUE, unit);
        need_range(e, "capsule half_height", s->half_height, 0, AB_PHYS_MAX_VALUE, unit);
        break;
    case AB_PHYS_SHAPE_BOX:
        need_half_extents(e, "box half_extents", s->half_extents, unit);
        break;
    default:
        fail(e, AB_E_RANGE, "%s type is unknown", "shape");
    }
}

std::unique_ptr<btCollisionShape> make_shape(const ab_phys_world *w, const ab_phys_shape *s)
{
    switch (s->type) {
    case AB_PHYS_SHAPE_SPHERE:
        return std::unique_ptr<btCollisionShape>(new btSphereShape(btScalar(s->radius)));
    case AB_PHYS_SHAPE_CAPSULE:
        return std::unique_ptr<btCollisionShape>(
            new btCapsuleShape(btScalar(s->radius), btScalar(2.0 * s->half_height)));
    case AB_PHYS_SHAPE_BOX: {
        std::unique_ptr<btBoxShape> b(new btBoxShape(bv(s->half_extents)));
        b->setMargin(btScalar(box_margin(w, s->half_extents)));
        return std::unique_ptr<btCollisionShape>(b.release());
    }
    default:
        return std::unique_ptr<btCollisionShape>(new btEmptyShape());
    }
}

// Adds a finished object: reserve first so nothing after the Bullet call
// can throw.
int push_object(ab_phys_world *w, std::unique_ptr<Object> o, int group, int mask)
{
    w->objects.reserve(w->objects.size() + 1);
    o->handle = (int)w->objects.size();
    o->obj->setUserIndex(o->handle);
    if (o->kind == AB_PHYS_STATIC)
        w->world->addCollisionObject(o->obj.get(), group, mask);
    else
        w->world->addRigidBody(o->body(), group, mask);
    w->objects.push_back(std::move(o));
    return w->objects.back()->handle;
}

const Object *object_of(const ab_phys_world *w, const btCollisionObject *obj)
{
    int h = obj->getUserIndex();
    if (h < 0 || h >= (int)w->objects.size())
        return nullptr;
    const Object *o = w->objects[(size_t)h].get();
    return o->obj.get() == obj ? o : nullptr;
}

// ---------------------------------------------------------------- queries

// Closest ray hit with a total order: equal fractions go to the lower
// handle. Bullet only offers hits strictly closer than m_closestHitFraction,
// so that is kept one float above the best fraction.
// A static box, which rays meet by ray_box rather than through Bullet:
// Bullet's GJK cast misses a box 1000 long from 0.65 away (single
// precision), and a hand never found the wall nor a foot a long floor.
bool exact_box(const ab_phys_world *w, const btCollisionObject *co)
{
    const Object *o = object_of(w, co);
    return o && o->kind == AB_PHYS_STATIC &&
           co->getCollisionShape()->getShapeType() == BOX_SHAPE_PROXYTYPE;
}

// Where the segment from + f (to - from), f in [0, 1], enters box co (slabs,
// in the box's frame): false when it does not, or starts inside it (as a
// Bullet ray does not see what it starts in). *normal: the face's, world.
bool ray_box(const btCollisionObject *co, const btVector3 &from, const btVector3 &to, double *f,
             btVector3 *normal)
{
    const btBoxShape *box = static_cast<const btBoxShape *>(co->getCollisionShape());
    btVector3 he = box->getHalfExtentsWithMargin();
    const btTransform &t = co->getWorldTransform();
    btVector3 a = t.invXform(from), b = t.invXform(to), d = b - a;
    double enter = -1, leave = 2;
    int axis = -1;
    double sign = 0;
    for (int k = 0; k < 3; k++) {
        double lo = -he[k], hi = he[k];
        if (std::fabs(d[k]) < 1e-300) {
            if (a[k] < lo || a[k] > hi)
                return false;
            continue;
        }
        double t0 = (lo - a[k]) / d[k], t1 = (hi - a[k]) / d[k], s = -1;
        if (t0 > t1) {
            std::swap(t0, t1);
            s = 1;
        }
        if (t0 > enter) {
            enter = t0;
            axis = k;
            sign = s;
        }
        leave = std::min(leave, t1);
    }
    if (axis < 0 || !(enter > 0) || enter > leave || enter > 1)
        return false;
    btVector3 n(0, 0, 0);
    n[axis] = btScalar(sign);
    *f = enter;
    *normal = t.getBasis() * n;
    return true;
}

struct RayCallback : btCollisionWorld::RayResultCallback {
    const ab_phys_world *w;
    btScalar best = 2;
    int best_handle = -1;
    btVector3 best_normal{0, 0, 0};
    explicit RayCallback(const ab_phys_world *world) : w(world) {}
    bool needsCollision(btBroadphaseProxy *proxy) const override
    {
        return RayResultCallback::needsCollision(proxy) &&
               !exact_box(w, static_cast<const btCollisionObject *>(proxy->m_clientObject));
    }
    btScalar addSingleResult(btCollisionWorld::LocalRayResult &r, bool normal_in_world) override
    {
        const Object *o = object_of(w, r.m_collisionObject);
        if (o) {
            int h = o->handle;
            if (r.m_hitFraction < best || (r.m_hitFraction == best && h < best_handle)) {
                best = r.m_hitFraction;
                best_handle = h;
                best_normal = normal_in_world
                                  ? r.m_hitNormalLocal
                                  : r.m_collisionObject->getWorldTransform().getBasis() *
                                        r.m_hitNormalLocal;
                m_collisionObject = r.m_collisionObject;
            }
        }
        m_closestHitFraction = best < 1 ? std::nextafter(best, btScalar(2)) : btScalar(1);
        return m_closestHitFraction;
    }
};

// Bullet's ray test (set up in cb), with the static boxes it skips met by
// ray_box: the nearest hit of either in cb.
void ray_nearest(const ab_phys_world *w, const btVector3 &from, const btVector3 &to,
                 RayCallback *cb)
{
    w->world->rayTest(from, to, *cb);
    if (!(cb->m_collisionFilterMask & G_STATIC))
        return;
    for (const auto &op : w->objects) {
        double f;
        btVector3 n;
        if (!op->obj || !exact_box(w, op->obj.get()) || !ray_box(op->obj.get(), from, to, &f, &n))
            continue;
        if (f < cb->best || (f == cb->best && op->handle < cb->best_handle)) {
            cb->best = btScalar(f);
            cb->best_handle = op->handle;
            cb->best_normal = n;
        }
    }
}

// A sphere against a box, the box's closest point worked out exactly:
// Bullet's answer drifts with the box's size in single precision (a wall
// 1000 long, 0.65 from a sphere's centre, came back 0.72 away with its
// normal tilted 16 degrees, and a hand never found it). A centre inside
// the box keeps Bullet's answer.
void exact_sphere_box(const btCollisionObject *a, const btCollisionObject *b, ab_v3 *point,
                      ab_v3 *normal, double *distance)
{
    if (a->getCollisionShape()->getShapeType() != SPHERE_SHAPE_PROXYTYPE ||
        b->getCollisionShape()->getShapeType() != BOX_SHAPE_PROXYTYPE)
        return;
    const btSphereShape *sphere = static_cast<const btSphereShape *>(a->getCollisionShape());
    const btBoxShape *box = static_cast<const btBoxShape *>(b->getCollisionShape());
    btVector3 he = box->getHalfExtentsWithMargin();
    const btTransform &t = b->getWorldTransform();
    btVector3 centre = a->getWorldTransform().getOrigin();
    btVector3 local = t.invXform(centre), q = local;
    for (int k = 0; k < 3; k++)
        q[k] = std::max(-he[k], std::min(he[k], q[k]));
    if (q == local)
        return;
    ab_v3 p = av(t(q)), c = av(centre), diff = sub(c, p);
    double len = std::sqrt(dot(diff, diff));
    if (!(len > 0) || !std::isfinite(len))
        return;
    *point = p;
    *normal = scale(diff, 1.0 / len);
    *distance = len - sphere->getRadius();
}

struct ContactCallback : btCollisionWorld::ContactResultCallback {
    const ab_phys_world *w;
    const btCollisionObject *self;
    std::vector<ab_phys_contact> *out;
    double limit;  // keep contacts with Bullet distance <= limit
    double offset; // added to the Bullet distance when reporting
    ContactCallback(const ab_phys_world *world, const btCollisionObject *s,
                    std::vector<ab_phys_contact> *o, double lim, double off)
        : w(world), self(s), out(o), limit(lim), offset(off)
    {
    }
    btScalar addSingleResult(btManifoldPoint &cp, const btCollisionObjectWrapper *w0, int, int,
                             const btCollisionObjectWrapper *w1, int, int) override
    {
        const btCollisionObject *o0 = w0->getCollisionObject();
        const btCollisionObject *o1 = w1->getCollisionObject();
        const btCollisionObject *other;
        ab_v3 n, p;
        if (o0 == self) {
            other = o1;
            n = av(cp.m_normalWorldOnB);
            p = av(cp.m_positionWorldOnB);
        } else {
            other = o0;
            n = scale(av(cp.m_normalWorldOnB), -1);
            p = av(cp.m_positionWorldOnA);
        }
        double d = cp.getDistance();
        const Object *o = object_of(w, other);
        if (!o || !(d <= limit) || !std::isfinite(d) || !ab_v3_finite(p))
            return 0;
        exact_sphere_box(self, other, &p, &n, &d);
        ab_v3 nn = norm_or(n, w->up);
        ab_phys_contact c;
        c.point = p;
        c.normal = nn;
        c.distance = d + offset;
        c.handle = o->handle;
        c.id = o->id;
        c.kind = o->kind;
        out->push_back(c);
        return 0;
    }
};

bool contact_less(const ab_phys_contact &a, const ab_phys_contact &b)
{
    if (a.distance != b.distance)
        return a.distance < b.distance;
    if (a.handle != b.handle)
        return a.handle < b.handle;
    const double ka[6] = {a.point.x, a.point.y, a.point.z, a.normal.x, a.normal.y, a.normal.z};
    const double kb[6] = {b.point.x, b.point.y, b.point.z, b.normal.x, b.normal.y, b.normal.z};
    for (int i = 0; i < 6; i++)
        if (ka[i] != kb[i])
            return ka[i] < kb[i];
    return false;
}

// Runs contactTest for `obj` and leaves the sorted contacts in w->scratch.
void collect_contacts(ab_phys_world *w, btCollisionObject *obj, int mask, double limit,
                      double offset)
{
    w->scratch.clear();
    ContactCallback cb(w, obj, &w->scratch, limit, offset);
    cb.m_collisionFilterGroup = G_QUERY;
    cb.m_collisionFilterMask = mask;
    w->world->contactTest(obj, cb);
    std::sort(w->scratch.begin(), w->scratch.end(), contact_less);
}

void copy_contacts(const ab_phys_world *w, ab_phys_contact *out, int cap, int *count)
{
    int n = (int)std::min<size_t>(w->scratch.size(), (size_t)0x7fffffff);
    if (count)
        *count = n;
    int k = std::min(n, cap);
    for (int i = 0; i < k; i++)
        out[i] = contact_out(w, w->scratch[(size_t)i]);
}

void deepest_of(const ab_phys_world *w, double *depth, ab_phys_contact *deepest)
{
    double d = 0;
    ab_phys_contact best{};
    best.handle = best.id = -1;
    if (!w->scratch.empty() && w->scratch[0].distance < 0) {
        best = w->scratch[0];
        d = -best.distance;
    }
    if (depth)
        *depth = from_m(w, d);
    if (deepest)
        *deepest = best.handle >= 0 ? contact_out(w, best) : best;
}

// ---------------------------------------------------------------- character

struct SweepHit {
    bool hit = false;
    double fraction = 1;
    ab_v3 normal{0, 0, 0};
    int handle = -1;
};

struct SweepCallback : btCollisionWorld::ConvexResultCallback {
    const ab_phys_world *w;
    btVector3 dir;
    SweepHit res;
    SweepCallback(const ab_phys_world *world, const btVector3 &d) : w(world), dir(d)
    {
        m_collisionFilterGroup = G_QUERY;
        m_collisionFilterMask = G_STATIC;
    }
    btScalar addSingleResult(btCollisionWorld::LocalConvexResult &r, bool normal_in_world) override
    {
        btVector3 n = normal_in_world
                          ? r.m_hitNormalLocal
                          : r.m_hitCollisionObject->getWorldTransform().getBasis() *
                                r.m_hitNormalLocal;
        // Surfaces the motion leaves or grazes do not stop it.
        if (!(n.dot(dir) < btScalar(-1e-4)))
            return m_closestHitFraction;
        const Object *o = object_of(w, r.m_hitCollisionObject);
        if (!o)
            return m_closestHitFraction;
        m_closestHitFraction = r.m_hitFraction;
        res.hit = true;
        res.fraction = r.m_hitFraction;
        res.normal = av(n);
        res.handle = o->handle;
        return r.m_hitFraction;
    }
};

inline ab_v3 centre_of(const ab_phys_character *c, ab_v3 foot)
{
    return add(foot, scale(c->w->up, c->height * 0.5));
}

SweepHit sweep(const ab_phys_character *c, ab_v3 from, ab_v3 to)
{
    ab_v3 d = sub(to, from);
    double l = len(d);
    SweepHit none;
    if (!(l > 1e-9))
        return none;
    btVector3 dir = bv(scale(d, 1.0 / l));
    SweepCallback cb(c->w, dir);
    btTransform a(btQuaternion::getIdentity(), bv(from));
    btTransform b(btQuaternion::getIdentity(), bv(to));
    c->w->world->convexSweepTest(c->shape.get(), a, b, cb);
    if (cb.res.hit) {
        cb.res.normal = norm_or(cb.res.normal, scale(d, -1.0 / l));
        cb.res.fraction = std::min(1.0, std::max(0.0, cb.res.fraction));
    }
    return cb.res;
}

enum SlideMode { SLIDE_HORIZONTAL, SLIDE_VERTICAL };

struct SlideInfo {
    int hits = 0;
    bool blocked = false; // horizontal: hit a steep surface
    bool landed = false;  // vertical: stopped on walkable ground going down
    ab_v3 ground_normal{0, 0, 0};
    int ground_handle = -1;
    int nclip = 0;
    ab_v3 clip[SLIDE_ITERATIONS]; // planes hit (vertical pass), for the velocity
};

// How far to stop short of a hit along `dir` so the gap to the plane with
// normal n grows by the skin: never more than the distance moved.
double back_off(const ab_phys_character *c, ab_v3 dir, ab_v3 n, double along)
{
    double into = -dot(dir, n);
    double b = into > 1e-6 ? c->skin / into : along;
    return std::min(b, along);
}

// Moves the capsule centre by `disp`, sliding along what it hits.
ab_v3 slide(const ab_phys_character *c, ab_v3 pos, ab_v3 disp, SlideMode mode, SlideInfo *info)
{
    const ab_v3 up = c->w->up;
    ab_v3 planes[SLIDE_ITERATIONS];
    int np = 0;
    ab_v3 rem = disp;
    for (int it = 0; it < SLIDE_ITERATIONS; it++) {
        double l = len(rem);
        if (!(l > 1e-9))
            break;
        ab_v3 dir = scale(rem, 1.0 / l);
        SweepHit h = sweep(c, pos, add(pos, rem));
        if (!h.hit) {
            pos = add(pos, rem);
            break;
        }
        info->hits++;
        double along = h.fraction * l;
        ab_v3 n = h.normal;
        bool walkable = dot(n, up) >= c->cos_slope;
        if (mode == SLIDE_VERTICAL && walkable && dot(dir, up) < 0) {
            pos = add(pos, scale(dir, along - back_off(c, dir, n, along)));
            info->landed = true;
            info->ground_normal = n;
            info->ground_handle = h.handle;
            break;
        }
        if (mode == SLIDE_HORIZONTAL && !walkable) {
            // Walls are slid along horizontally, never climbed.
            ab_v3 flat = sub(n, scale(up, dot(n, up)));
            if (len(flat) > 1e-6)
                n = norm_or(flat, n);
            info->blocked = true;
        }
        if (mode == SLIDE_VERTICAL && info->nclip < SLIDE_ITERATIONS)
            info->clip[info->nclip++] = n;
        double moved = along - back_off(c, dir, n, along);
        pos = add(pos, scale(dir, moved));
        // All that is left (the backed-off part too) slides along the plane.
        rem = scale(dir, l - moved);
        double into = dot(rem, n);
        if (into < 0)
            rem = sub(rem, scale(n, into));
        // In a crease of two planes, move along their common line.
        for (int k = 0; k < np; k++) {
            if (dot(rem, planes[k]) < -1e-12) {
                ab_v3 line = cross(planes[k], n);
                double ll = len(line);
                if (ll < 1e-6) {
                    rem = v3(0, 0, 0);
                } else {
                    line = scale(line, 1.0 / ll);
                    rem = scale(line, dot(rem, line));
                }
                break;
            }
        }
        planes[np++] = n;
    }
    return pos;
}

// Straight sweep without sliding; returns the distance moved (stops short
// of a hit by the skin).
double probe(const ab_phys_character *c, ab_v3 pos, ab_v3 dir, double dist, SweepHit *hit)
{
    SweepHit h = sweep(c, pos, add(pos, scale(dir, dist)));
    if (hit)
        *hit = h;
    if (!h.hit)
        return dist;
    double along = h.fraction * dist;
    return std::max(0.0, along - back_off(c, dir, h.normal, along));
}

// Pushes the capsule out of static geometry it overlaps or nearly touches,
// back to the skin gap. Sweeps that start closer than Bullet's own stopping
// distance (0.001) report a hit at once for any motion with the slightest
// component into the surface, so the gap is restored before moving.
ab_v3 recover(ab_phys_character *c, ab_v3 centre)
{
    ab_phys_world *w = c->w;
    for (int it = 0; it < RECOVER_ITERATIONS; it++) {
        btCollisionObject probe_obj;
        probe_obj.setCollisionShape(c->shape.get());
        probe_obj.setWorldTransform(btTransform(btQuaternion::getIdentity(), bv(centre)));
        collect_contacts(w, &probe_obj, G_STATIC, c->skin, 0.0);
        if (w->scratch.empty() || !(w->scratch[0].distance < 0.5 * c->skin))
            break;
        const ab_phys_contact &near = w->scratch[0];
        centre = add(centre, scale(near.normal, c->skin - near.distance));
    }
    return centre;
}

void ground_probe(ab_phys_character *c)
{
    SweepHit h;
    ab_v3 centre = centre_of(c, c->foot);
    probe(c, centre, scale(c->w->up, -1), c->step_h + 2 * c->skin, &h);
    bool walkable = h.hit && dot(h.normal, c->w->up) >= c->cos_slope;
    ab_phys_character_state &s = c->st;
    s.position = c->foot;
    s.velocity = v3(0, 0, 0);
    s.vertical_speed = 0;
    s.grounded = walkable;
    s.landed = false;
    s.impact_speed = 0;
    s.blocked = false;
    s.ground_normal = walkable ? h.normal : c->w->up;
    s.ground_handle = walkable ? h.handle : -1;
    s.ground_id = walkable ? c->w->objects[(size_t)h.handle]->id : -1;
    s.air_time = 0;
    c->vy = 0;
}

struct GroundMove {
    ab_v3 pos{0, 0, 0};
    bool supported = false; // walkable ground found below
    bool slid = false;      // the horizontal motion hit something
    bool blocked = false;   // ... and something steep
    int handle = -1;
    ab_v3 normal{0, 0, 0};
};

// The down sweep of a step up stopped with a steep normal: the capsule's
// round bottom resting on a corner (a stair's nosing). It is a step when
// the corner lies on the bottom half of the capsule, above the foot before
// the lift and ahead of it (a step up, not the edge of a drop) by no more
// than the step height, and the surface just past it (on the far side from
// the capsule's axis) is walkable ground level with it: a short ray down
// there tells.
// Without this a step higher than r (1 - cos max_slope) (0.29 r at 45
// degrees: 6 cm for a 1.8 m character) stopped the character.
bool on_step_edge(const ab_phys_character *c, ab_v3 start_foot, ab_v3 centre, ab_v3 n, ab_v3 dh)
{
    const ab_v3 up = c->w->up;
    if (!(dot(n, up) > 0.05))
        return false; // a wall's face, not a corner under the capsule
    if (!(dot(n, dh) < 0))
        return false; // a corner behind: the edge of a drop the capsule is leaving
    ab_v3 bottom = sub(centre, scale(up, c->height * 0.5 - c->radius));
    ab_v3 corner = sub(bottom, scale(n, c->radius));
    double rise = dot(sub(corner, start_foot), up);
    if (!(rise > c->skin && rise <= c->step_h + c->skin))
        return false;
    ab_v3 in = scale(n, -1);
    in = sub(in, scale(up, dot(in, up)));
    double l = len(in);
    if (!(l > 1e-9))
        return false;
    in = scale(in, 1.0 / l);
    double e = std::max(2 * c->skin, 0.02 * c->radius);
    ab_v3 from = add(add(corner, scale(in, e)), scale(up, e));
    ab_v3 to = sub(from, scale(up, 2 * e));
    RayCallback cb(c->w);
    cb.m_collisionFilterGroup = G_QUERY;
    cb.m_collisionFilterMask = G_STATIC;
    cb.m_flags = btTriangleRaycastCallback::kF_UseGjkConvexCastRaytest;
    ray_nearest(c->w, bv(from), bv(to), &cb);
    if (cb.best_handle < 0 || cb.best > 1)
        return false;
    ab_v3 rn = norm_or(av(cb.best_normal), up);
    return dot(rn, up) >= c->cos_slope;
}

// A grounded move: lift by up to `lift`, the horizontal motion with
// sliding, then down by what was risen plus step_h plus the slope's rise.
// Without walkable ground in reach it ends at the height it started from.
GroundMove ground_move(const ab_phys_character *c, ab_v3 pos, ab_v3 dh, double lift)
{
    const ab_v3 up = c->w->up;
    GroundMove r;
    ab_v3 p = pos;
    if (lift > 0)
        p = add(pos, scale(up, probe(c, pos, up, lift, nullptr)));
    SlideInfo hi;
    p = slide(c, p, dh, SLIDE_HORIZONTAL, &hi);
    r.slid = hi.hits > 0;
    r.blocked = hi.blocked;
    double rise = dot(sub(p, pos), up);
    double down = std::max(0.0, rise) + c->step_h + len(dh) * c->tan_slope;
    SweepHit h;
    double moved = probe(c, p, scale(up, -1), down, &h);
    if (h.hit && dot(h.normal, up) >= c->cos_slope) {
        r.pos = sub(p, scale(up, moved));
        r.supported = true;
        r.handle = h.handle;
        r.normal = h.normal;
    } else if (h.hit && lift > 0 &&
               on_step_edge(c, sub(pos, scale(up, c->height * 0.5)), sub(p, scale(up, moved)),
                            h.normal, dh)) {
        r.pos = sub(p, scale(up, moved));
        r.supported = true;
        r.handle = h.handle;
        r.normal = up;
    } else {
        r.pos = sub(p, scale(up, std::min(moved, std::max(0.0, rise))));
    }
    return r;
}

void character_move(ab_phys_character *c, ab_v3 vel, double jump)
{
    ab_phys_world *w = c->w;
    const ab_v3 up = w->up;
    const double dt = w->step;
    const double g = dot(w->gravity, up); // signed acceleration along up
    ab_phys_character_state &s = c->st;
    ab_v3 start_foot = c->foot;
    ab_v3 pos = recover(c, centre_of(c, c->foot));
    ab_v3 dh = scale(sub(vel, scale(up, dot(vel, up))), dt);
    bool grounded = s.grounded;
    s.landed = false;
    s.impact_speed = 0;
    s.blocked = false;
    if (grounded && jump > 0) {
        grounded = false;
        c->vy = jump;
    }
    int ground_handle = -1;
    ab_v3 ground_normal = up;
    if (grounded) {
        // First with a step up; when that slid along something, also
        // without, and keep the one that got further on supported ground
        // (a step up at a wall taller than the step finds only the wall's
        // top edge below it).
        GroundMove a = ground_move(c, pos, dh, c->step_h);
        GroundMove m = a;
        if (a.slid || !a.supported) {
            GroundMove b = ground_move(c, pos, dh, 0);
            double pa = dot(sub(a.pos, pos), dh), pb = dot(sub(b.pos, pos), dh);
            if (!a.supported || (b.supported && pb > pa + 1e-12))
                m = b;
        }
        pos = m.pos;
        s.blocked = m.blocked;
        if (m.supported) {
            ground_handle = m.handle;
            ground_normal = m.normal;
        } else {
            grounded = false;
            c->vy = 0;
        }
        s.air_time = 0;
    } else {
        SlideInfo hi;
        pos = slide(c, pos, dh, SLIDE_HORIZONTAL, &hi);
        s.blocked = hi.blocked;
        double v0 = c->vy;
        double dz = v0 * dt + 0.5 * g * dt * dt;
        SlideInfo vi;
        ab_v3 before = pos;
        pos = slide(c, pos, scale(up, dz), SLIDE_VERTICAL, &vi);
        s.air_time += dt;
        if (vi.landed) {
            double fallen = dot(sub(pos, before), up); // <= 0
            double v2 = v0 * v0 + 2.0 * g * fallen;
            s.landed = true;
            s.impact_speed = std::sqrt(std::max(0.0, v2));
            grounded = true;
            c->vy = 0;
            ground_handle = vi.ground_handle;
            ground_normal = vi.ground_normal;
            s.air_time = 0;
        } else {
            ab_v3 vv = scale(up, v0 + g * dt);
            for (int i = 0; i < vi.nclip; i++) {
                double into = dot(vv, vi.clip[i]);
                if (into < 0)
                    vv = sub(vv, scale(vi.clip[i], into));
            }
            c->vy = dot(vv, up);
        }
    }
    c->foot = sub(pos, scale(up, c->height * 0.5));
    s.position = c->foot;
    s.velocity = scale(sub(c->foot, start_foot), 1.0 / dt);
    s.grounded = grounded;
    s.vertical_speed = grounded ? 0 : c->vy;
    s.ground_normal = grounded ? norm_or(ground_normal, up) : up;
    s.ground_handle = grounded ? ground_handle : -1;
    s.ground_id = grounded && ground_handle >= 0 ? w->objects[(size_t)ground_handle]->id : -1;
}

// The joint frame's turn in its parent's frame for Bullet's angles of
// rotation order XYZ: the inverse of matrixToEulerXYZ, which reads the
// transpose of Rx(x) Ry(y) Rz(z) (checked in tests/unit/test_physics.c).
btMatrix3x3 euler_xyz(const btVector3 &a)
{
    btScalar cx = btCos(a.x()), sx = btSin(a.x()), cy = btCos(a.y()), sy = btSin(a.y());
    btScalar cz = btCos(a.z()), sz = btSin(a.z());
    btMatrix3x3 rx(1, 0, 0, 0, cx, -sx, 0, sx, cx);
    btMatrix3x3 ry(cy, 0, sy, 0, 1, 0, -sy, 0, cy);
    btMatrix3x3 rz(cz, -sz, 0, sz, cz, 0, 0, 0, 1);
    return (rx * ry * rz).transpose();
}

// Turns dynamic body o about its joint point, where the step left it, to
// the joint angles `to`, and stops its turning on each axis i the way
// stop[i] says (+1: its angle growing, -1: shrinking, 0: neither). Nothing
// else of its state changes: the joint point keeps its velocity (the
// solver's pull towards the parent included), and turning the other way,
// springs and gravity go on as before, so it still moves physically.
void turn_to(Object &o, const btVector3 &to, const int stop[3])
{
    btGeneric6DofSpring2Constraint *c = o.joint.get();
    btRigidBody *a = &c->getRigidBodyA(), *b = o.body();
    btVector3 pivot = c->getCalculatedTransformB().getOrigin();
    btVector3 pivot_velocity = b->getVelocityInLocalPoint(pivot - b->getCenterOfMassPosition());
    btTransform joint(c->getCalculatedTransformA().getBasis() * euler_xyz(to), pivot);
    b->setCenterOfMassTransform(joint * c->getFrameOffsetB().inverse());
    c->calculateTransforms();
    // Turning relative to the parent: the stopped part about each axis goes
    // (the axes the limit rows of the solver use). Bullet's angles count
    // against the right-hand turn about their axis: an angle grows as the
    // body turns the other way.
    btVector3 turn = b->getAngularVelocity() - a->getAngularVelocity();
    for (int i = 0; i < 3; i++) {
        btVector3 axis = c->getAxis(i);
        btScalar growth = -turn.dot(axis);
        if ((stop[i] > 0 && growth > 0) || (stop[i] < 0 && growth < 0))
            turn += growth * axis;
    }
    btVector3 spin = a->getAngularVelocity() + turn;
    b->setAngularVelocity(spin);
    b->setLinearVelocity(pivot_velocity + spin.cross(b->getCenterOfMassPosition() - pivot));
}

// Puts a dynamic body that the step left past its joint's angular limits
// back at them. The solver treats a limit as one more constraint row, as
// soft as a contact, so a kinematic body (a leg, an anchor jerked along)
// that drives a body outwards turns it as far as it likes; the limits are
// the joint's promise, so they win here. The body turns to the nearest pose
// inside them and its turning further out stops (an inelastic stop).
void hold_joint_limits(Object &o)
{
    btGeneric6DofSpring2Constraint *c = o.joint.get();
    c->calculateTransforms();
    btVector3 held;
    int stop[3] = {0, 0, 0};
    for (int i = 0; i < 3; i++) {
        const btRotationalLimitMotor2 *m = c->getRotationalLimitMotor(i);
        btScalar angle = c->getAngle(i);
        held[i] = btMin(btMax(angle, m->m_loLimit), m->m_hiLimit);
        stop[i] = angle > held[i] ? 1 : angle < held[i] ? -1 : 0;
    }
    if (stop[0] || stop[1] || stop[2])
        turn_to(o, held, stop);
}

// Deepest overlap (metres, 0 for none) of dynamic body o with kinematic
// bodies.
double kinematic_overlap(ab_phys_world *w, Object &o)
{
    collect_contacts(w, o.obj.get(), G_KINEMATIC, 0.0, 0.0);
    return w->scratch.empty() ? 0.0 : std::max(0.0, -w->scratch[0].distance);
}

// A bone a leg holds at a limit stays there while it overlaps the leg. Past
// the contact's first centimetres (where the leg pushed it to the limit) a
// capsule's contact normal is the shortest way out, which for a thigh
// coming up through a strip held at its limit is sideways: nothing then
// stopped the spring from swinging the strip back down through the thigh
// (the front of the skirt hung straight through the thighs of a landing
// crouch, well inside its limits). pressed[i] says which limit of axis i
// (+1 upper, -1 lower) the body was at, overlapping, when the step began.
const double PRESSED_OVERLAP = 0.002; // metres
const double AT_LIMIT = 2e-3;         // radians

void limits_pressed(ab_phys_world *w, Object &o, int pressed[3])
{
    btGeneric6DofSpring2Constraint *c = o.joint.get();
    c->calculateTransforms();
    bool any = false;
    for (int i = 0; i < 3; i++) {
        const btRotationalLimitMotor2 *m = c->getRotationalLimitMotor(i);
        btScalar angle = c->getAngle(i);
        pressed[i] = 0;
        if (m->m_loLimit < m->m_hiLimit)
            pressed[i] = angle >= m->m_hiLimit - AT_LIMIT   ? 1
                         : angle <= m->m_loLimit + AT_LIMIT ? -1
                                                            : 0;
        any |= pressed[i] != 0;
    }
    if (any && !(kinematic_overlap(w, o) > PRESSED_OVERLAP))
        pressed[0] = pressed[1] = pressed[2] = 0;
}

void hold_pressed(ab_phys_world *w, Object &o, const int pressed[3])
{
    if (!pressed[0] && !pressed[1] && !pressed[2])
        return;
    btGeneric6DofSpring2Constraint *c = o.joint.get();
    c->calculateTransforms();
    btVector3 to;
    int stop[3] = {0, 0, 0};
    bool off = false;
    for (int i = 0; i < 3; i++) {
        const btRotationalLimitMotor2 *m = c->getRotationalLimitMotor(i);
        to[i] = c->getAngle(i);
        if ((pressed[i] > 0 && to[i] < m->m_hiLimit) || (pressed[i] < 0 && to[i] > m->m_loLimit)) {
            to[i] = pressed[i] > 0 ? m->m_hiLimit : m->m_loLimit;
            stop[i] = -pressed[i]; // no turning back off the limit
            off = true;
        }
    }
    if (off && kinematic_overlap(w, o) > PRESSED_OVERLAP)
        turn_to(o, to, stop);
}

// Puts kinematic body b at t (metres) with the velocity it moves at in the
// next step.
void place_kinematic(ab_phys_world *w, btRigidBody *b, const btTransform &t, const btVector3 &v,
                     const btVector3 &spin)
{
    b->setWorldTransform(t);
    b->setInterpolationWorldTransform(t);
    b->setLinearVelocity(v);
    b->setAngularVelocity(spin);
    b->setInterpolationLinearVelocity(v);
    b->setInterpolationAngularVelocity(spin);
    w->world->updateSingleAabb(b);
}

void check_finite_bodies(ab_phys_world *w, ab_err *e)
{
    for (auto &op : w->objects) {
        if (op->kind != AB_PHYS_DYNAMIC)
            continue;
        btRigidBody *b = op->body();
        const btTransform &t = b->getWorldTransform();
        btQuaternion q = t.getRotation();
        const btScalar vals[13] = {
            t.getOrigin().x(),         t.getOrigin().y(),         t.getOrigin().z(),
            q.x(),                     q.y(),                     q.z(),
            q.w(),                     b->getLinearVelocity().x(), b->getLinearVelocity().y(),
            b->getLinearVelocity().z(), b->getAngularVelocity().x(), b->getAngularVelocity().y(),
            b->getAngularVelocity().z()};
        for (btScalar v : vals)
            if (!std::isfinite(v) || std::fabs(v) > btScalar(1e18)) {
                char what[64];
                snprintf(what, sizeof what, "dynamic body %d", op->handle);
                fail(e, AB_E_FAILED, "%s diverged (transform or velocity not finite)", what);
            }
    }
}

} // namespace

// ====================================================================== C API

extern "C" {

bool ab_phys_world_create(const ab_phys_world_desc *desc, ab_phys_world **out, ab_err *err)
{
    if (out)
        *out = nullptr;
    void *mem = nullptr;
    bool ok = guard(err, [&] {
        need_ptr(err, "out", out);
        ab_phys_world_desc d{};
        if (desc)
            d = *desc;
        if (d.up != 0 && d.up != 1 && d.up != 2)
            fail(err, AB_E_RANGE, "%s must be 1 (Y) or 2 (Z)", "up axis");
        if (d.unit != 0)
            need_range(err, "unit", d.unit, 1e-300, 1e300);
        double unit = d.unit != 0 ? d.unit : 1.0;
        need_v3(err, "gravity", d.gravity, unit);
        if (d.step != 0)
            need_range(err, "step", d.step, 1e-6, 1);
        if (d.solver_iterations != 0 && (d.solver_iterations < 1 || d.solver_iterations > 1000))
            fail(err, AB_E_RANGE, "%s must be in [1, 1000]", "solver_iterations");
        if (d.margin != 0)
            need_range(err, "margin", d.margin, 1e-6, 1e3, unit);
        mem = ab_mem_alloc(sizeof(ab_phys_world));
        if (!mem)
            throw std::bad_alloc();
        ab_phys_world *w = new (mem) ab_phys_world();
        try {
            w->up_axis = d.up == 2 ? 2 : 1;
            w->up = w->up_axis == 2 ? v3(0, 0, 1) : v3(0, 1, 0);
            w->step = d.step != 0 ? d.step : AB_PHYS_STEP_DEFAULT;
            w->unit = unit;
            w->margin = d.margin != 0 ? to_m(w, d.margin) : AB_PHYS_MARGIN_DEFAULT;
            if (d.weightless)
                w->gravity = v3(0, 0, 0);
            else if (d.gravity.x == 0 && d.gravity.y == 0 && d.gravity.z == 0)
                w->gravity = scale(w->up, -AB_PHYS_GRAVITY_DEFAULT);
            else
                w->gravity = to_m(w, d.gravity);
            w->config.reset(new btDefaultCollisionConfiguration());
            w->dispatcher.reset(new Dispatcher(w->config.get()));
            w->broadphase.reset(new btDbvtBroadphase());
            w->solver.reset(new btSequentialImpulseConstraintSolver());
            w->world.reset(new World(w->dispatcher.get(), w->broadphase.get(), w->solver.get(),
                                     w->config.get()));
            w->world->step = btScalar(w->step);
            w->world->setGravity(bv(w->gravity));
            w->world->getSolverInfo().m_numIterations =
                d.solver_iterations ? d.solver_iterations : AB_PHYS_ITERATIONS_DEFAULT;
            w->scratch.reserve(64);
        } catch (...) {
            w->~ab_phys_world();
            throw;
        }
        *out = w;
    });
    if (!ok && mem && !(out && *out))
        ab_mem_free(mem);
    return ok;
}

void ab_phys_world_destroy(ab_phys_world *w)
{
    if (!w)
        return;
    try {
        w->~ab_phys_world();
    } catch (...) {
    }
    ab_mem_free(w);
}

double ab_phys_world_step_length(const ab_phys_world *w) { return w->step; }
ab_v3 ab_phys_world_up(const ab_phys_world *w) { return w->up; }
ab_v3 ab_phys_world_gravity(const ab_phys_world *w) { return from_m(w, w->gravity); }
double ab_phys_world_unit(const ab_phys_world *w) { return w->unit; }
long ab_phys_world_ticks(const ab_phys_world *w) { return w->ticks; }
int ab_phys_object_count(const ab_phys_world *w) { return (int)w->objects.size(); }

bool ab_phys_object_info(const ab_phys_world *w, int handle, ab_phys_kind *kind, int *id,
                         ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        const Object &o = object_at(w, handle, err);
        if (kind)
            *kind = o.kind;
        if (id)
            *id = o.id;
    });
}

bool ab_phys_step(ab_phys_world *w, ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        btScalar dt = btScalar(w->step);
        // A kinematic body not moved since the last step stands still in
        // this one.
        for (auto &o : w->objects)
            if (o->kind == AB_PHYS_KINEMATIC && !o->moving)
                place_kinematic(w, o->body(), o->body()->getWorldTransform(), btVector3(0, 0, 0),
                                btVector3(0, 0, 0));
        std::vector<std::array<int, 3>> &pressed = w->pressed;
        pressed.assign(w->objects.size(), {0, 0, 0});
        for (size_t i = 0; i < w->objects.size(); i++)
            if (w->objects[i]->joint)
                limits_pressed(w, *w->objects[i], pressed[i].data());
        w->world->stepSimulation(dt, 1, dt);
        w->ticks++;
        // Bullet leaves kinematic bodies where the step began: they end it
        // at their targets, with the velocity that took them there.
        for (auto &o : w->objects)
            if (o->kind == AB_PHYS_KINEMATIC && o->moving) {
                btRigidBody *b = o->body();
                place_kinematic(w, b, o->target, b->getLinearVelocity(), b->getAngularVelocity());
                o->moving = false;
            }
        check_finite_bodies(w, err);
        // In creation order: a parent is back inside its limits before its
        // children are measured against it.
        for (size_t i = 0; i < w->objects.size(); i++)
            if (w->objects[i]->joint) {
                w->world->updateSingleAabb(w->objects[i]->obj.get());
                hold_joint_limits(*w->objects[i]);
                hold_pressed(w, *w->objects[i], pressed[i].data());
            }
        // Bullet refreshes bounding boxes before it integrates; queries
        // right after the step must see the bodies where they are now.
        for (auto &o : w->objects)
            if (o->kind == AB_PHYS_DYNAMIC)
                w->world->updateSingleAabb(o->obj.get());
    });
}

// ------------------------------------------------------------ static geometry

bool ab_phys_add_box(ab_phys_world *w, const ab_phys_box *box, int *handle, ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        need_ptr(err, "box", box);
        need_half_extents(err, "box half_extents", box->half_extents, w->unit);
        need_v3(err, "box position", box->position, w->unit);
        need_quat(err, "box rotation", box->rotation);
        check_material(err, &box->material);
        std::unique_ptr<Object> o(new Object());
        o->kind = AB_PHYS_STATIC;
        o->id = box->id;
        ab_v3 half = to_m(w, box->half_extents);
        std::unique_ptr<btBoxShape> s(new btBoxShape(bv(half)));
        s->setMargin(btScalar(box_margin(w, half)));
        o->shape.reset(s.release());
        o->obj.reset(new btCollisionObject());
        o->obj->setCollisionShape(o->shape.get());
        o->obj->setWorldTransform(xf(to_m(w, box->position), box->rotation));
        material_in(err, &box->material, o->obj.get());
        int h = push_object(w, std::move(o), G_STATIC, M_STATIC);
        if (handle)
            *handle = h;
    });
}

bool ab_phys_add_plane(ab_phys_world *w, const ab_phys_plane *plane, int *handle, ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        need_ptr(err, "plane", plane);
        need_v3(err, "plane normal", plane->normal);
        need_finite(err, "plane constant", plane->constant, w->unit);
        check_material(err, &plane->material);
        double l = len(plane->normal);
        if (!(l > 1e-9))
            fail(err, AB_E_RANGE, "%s is the zero vector", "plane normal");
        ab_v3 n = scale(plane->normal, 1.0 / l);
        std::unique_ptr<Object> o(new Object());
        o->kind = AB_PHYS_STATIC;
        o->id = plane->id;
        o->shape.reset(new btStaticPlaneShape(bv(n), btScalar(to_m(w, plane->constant))));
        o->obj.reset(new btCollisionObject());
        o->obj->setCollisionShape(o->shape.get());
        o->obj->setWorldTransform(btTransform::getIdentity());
        material_in(err, &plane->material, o->obj.get());
        int h = push_object(w, std::move(o), G_STATIC, M_STATIC);
        if (handle)
            *handle = h;
    });
}

bool ab_phys_add_mesh(ab_phys_world *w, const ab_phys_mesh *mesh, int *handle, ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        need_ptr(err, "mesh", mesh);
        const int limit = 1 << 24;
        if (mesh->nvertices < 3 || mesh->nvertices > limit)
            fail(err, AB_E_RANGE, "%s must be in [3, %g]", "mesh vertex count", (double)limit);
        if (mesh->ntriangles < 1 || mesh->ntriangles > limit)
            fail(err, AB_E_RANGE, "%s must be in [1, %g]", "mesh triangle count", (double)limit);
        need_ptr(err, "mesh vertices", mesh->vertices);
        need_ptr(err, "mesh indices", mesh->indices);
        need_v3(err, "mesh position", mesh->position, w->unit);
        need_quat(err, "mesh rotation", mesh->rotation);
        need_v3(err, "mesh scale", mesh->scale);
        check_material(err, &mesh->material);
        ab_v3 sc = mesh->scale;
        if (sc.x == 0 && sc.y == 0 && sc.z == 0)
            sc = v3(1, 1, 1);
        if (sc.x == 0 || sc.y == 0 || sc.z == 0)
            fail(err, AB_E_RANGE, "%s has a zero component", "mesh scale");
        std::unique_ptr<Object> o(new Object());
        o->kind = AB_PHYS_STATIC;
        o->id = mesh->id;
        o->verts.resize((size_t)mesh->nvertices * 3);
        for (int i = 0; i < mesh->nvertices; i++) {
            ab_v3 v = v3(mesh->vertices[3 * i] * sc.x, mesh->vertices[3 * i + 1] * sc.y,
                         mesh->vertices[3 * i + 2] * sc.z);
            need_v3(err, "mesh vertex (scaled)", v, w->unit);
            v = to_m(w, v);
            o->verts[(size_t)3 * i] = btScalar(v.x);
            o->verts[(size_t)3 * i + 1] = btScalar(v.y);
            o->verts[(size_t)3 * i + 2] = btScalar(v.z);
        }
        o->tris.reserve((size_t)mesh->ntriangles * 3);
        for (int t = 0; t < mesh->ntriangles; t++) {
            const int *ix = mesh->indices + 3 * (size_t)t;
            for (int k = 0; k < 3; k++)
                if (ix[k] < 0 || ix[k] >= mesh->nvertices) {
                    char what[64];
                    snprintf(what, sizeof what, "mesh triangle %d", t);
                    fail(err, AB_E_RANGE, "%s has a vertex index outside [0, %g)", what,
                         (double)mesh->nvertices);
                }
            // Slivers and repeated vertices give Bullet zero normals: drop them
            // (judged in float, as Bullet will see them).
            const btScalar *p0 = &o->verts[(size_t)3 * ix[0]];
            const btScalar *p1 = &o->verts[(size_t)3 * ix[1]];
            const btScalar *p2 = &o->verts[(size_t)3 * ix[2]];
            ab_v3 a = v3(p0[0], p0[1], p0[2]), b = v3(p1[0], p1[1], p1[2]),
                  c = v3(p2[0], p2[1], p2[2]);
            ab_v3 e1 = sub(b, a), e2 = sub(c, a), e3 = sub(c, b);
            double emax = std::max(dot(e1, e1), std::max(dot(e2, e2), dot(e3, e3)));
            double area2 = len(cross(e1, e2));
            if (!(emax > 0) || !(area2 > 1e-6 * emax))
                continue;
            o->tris.push_back(ix[0]);
            o->tris.push_back(ix[1]);
            o->tris.push_back(ix[2]);
        }
        if (o->tris.empty())
            fail(err, AB_E_RANGE, "%s has no triangle of nonzero area", "mesh");
        o->iface.reset(new btTriangleIndexVertexArray((int)(o->tris.size() / 3), o->tris.data(),
                                                      3 * (int)sizeof(int), mesh->nvertices,
                                                      o->verts.data(),
                                                      3 * (int)sizeof(btScalar)));
        std::unique_ptr<btBvhTriangleMeshShape> s(
            new btBvhTriangleMeshShape(o->iface.get(), true, true));
        s->setMargin(btScalar(w->margin));
        o->shape.reset(s.release());
        o->obj.reset(new btCollisionObject());
        o->obj->setCollisionShape(o->shape.get());
        o->obj->setWorldTransform(xf(to_m(w, mesh->position), mesh->rotation));
        material_in(err, &mesh->material, o->obj.get());
        int h = push_object(w, std::move(o), G_STATIC, M_STATIC);
        if (handle)
            *handle = h;
    });
}

int ab_phys_mesh_triangles(const ab_phys_world *w, int handle)
{
    if (handle < 0 || handle >= (int)w->objects.size())
        return -1;
    const Object &o = *w->objects[(size_t)handle];
    return o.iface ? (int)(o.tris.size() / 3) : -1;
}

// ------------------------------------------------------------------- bodies

ab_phys_joint ab_phys_joint_default(void)
{
    ab_phys_joint j{};
    j.set = true;
    j.lower[0] = -0.5;
    j.lower[1] = -0.1;
    j.lower[2] = 0;
    j.upper[0] = 0.35;
    j.upper[1] = 0.1;
    j.upper[2] = 0;
    j.stiffness[0] = j.stiffness[1] = 50;
    j.damping[0] = j.damping[1] = 5;
    return j;
}

} // extern "C": C++ helpers need C++ linkage
namespace {

btTransform shape_local(const ab_phys_shape *s)
{
    if (s->type == AB_PHYS_SHAPE_NONE)
        return btTransform::getIdentity();
    return xf(s->offset, s->rotation);
}

btTransform body_frame(const Object &o)
{
    return o.obj->getWorldTransform() * o.local.inverse();
}

void check_joint(ab_err *e, const ab_phys_joint *j)
{
    static const char *const names[3] = {"joint X", "joint Y", "joint Z"};
    const double lim[3] = {AB_PI, AB_PI / 2, AB_PI};
    for (int i = 0; i < 3; i++) {
        char what[64];
        snprintf(what, sizeof what, "%s lower limit", names[i]);
        need_range(e, what, j->lower[i], -lim[i], lim[i]);
        snprintf(what, sizeof what, "%s upper limit", names[i]);
        need_range(e, what, j->upper[i], -lim[i], lim[i]);
        if (j->lower[i] > j->upper[i])
            fail(e, AB_E_RANGE, "%s lower limit is above its upper limit", names[i]);
        snprintf(what, sizeof what, "%s stiffness", names[i]);
        need_range(e, what, j->stiffness[i], 0, 1e6);
        snprintf(what, sizeof what, "%s damping", names[i]);
        need_range(e, what, j->damping[i], 0, 1e6);
    }
}

} // namespace
extern "C" {

bool ab_phys_add_kinematic(ab_phys_world *w, const ab_phys_kinematic_desc *desc, int *handle,
                           ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        need_ptr(err, "kinematic desc", desc);
        check_shape(err, &desc->shape, true, w->unit);
        need_v3(err, "kinematic position", desc->position, w->unit);
        need_quat(err, "kinematic rotation", desc->rotation);
        check_material(err, &desc->material);
        ab_phys_shape shape = shape_to_m(w, &desc->shape);
        std::unique_ptr<Object> o(new Object());
        o->kind = AB_PHYS_KINEMATIC;
        o->id = desc->id;
        o->anchor = shape.type == AB_PHYS_SHAPE_NONE;
        o->local = shape_local(&shape);
        o->shape = make_shape(w, &shape);
        btRigidBody::btRigidBodyConstructionInfo ci(0, nullptr, o->shape.get());
        ci.m_startWorldTransform = xf(to_m(w, desc->position), desc->rotation) * o->local;
        std::unique_ptr<btRigidBody> b(new btRigidBody(ci));
        b->setCollisionFlags(b->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
        b->setActivationState(DISABLE_DEACTIVATION);
        o->obj.reset(b.release());
        material_in(err, &desc->material, o->obj.get());
        bool anchor = o->anchor;
        int h = push_object(w, std::move(o), anchor ? 0 : G_KINEMATIC, anchor ? 0 : M_KINEMATIC);
        if (handle)
            *handle = h;
    });
}

static bool kinematic_set(ab_phys_world *w, int handle, ab_v3 position, ab_quat rotation,
                          bool teleport, ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        Object &o = body_at(w, handle, err);
        if (o.kind != AB_PHYS_KINEMATIC) {
            char what[64];
            snprintf(what, sizeof what, "handle %d", handle);
            fail(err, AB_E_MISMATCH, "%s is not a kinematic body", what);
        }
        need_v3(err, "kinematic position", position, w->unit);
        need_quat(err, "kinematic rotation", rotation);
        btTransform t = xf(to_m(w, position), rotation) * o.local;
        btRigidBody *b = o.body();
        if (teleport) {
            o.moving = false;
            place_kinematic(w, b, t, btVector3(0, 0, 0), btVector3(0, 0, 0));
        } else {
            // It gets there during the next step (see World).
            o.moving = true;
            o.target = t;
            btVector3 v, spin;
            btTransformUtil::calculateVelocity(b->getWorldTransform(), t, btScalar(w->step), v,
                                               spin);
            place_kinematic(w, b, b->getWorldTransform(), v, spin);
        }
    });
}

bool ab_phys_kinematic_move(ab_phys_world *w, int handle, ab_v3 position, ab_quat rotation,
                            ab_err *err)
{
    return kinematic_set(w, handle, position, rotation, false, err);
}

bool ab_phys_kinematic_teleport(ab_phys_world *w, int handle, ab_v3 position, ab_quat rotation,
                                ab_err *err)
{
    return kinematic_set(w, handle, position, rotation, true, err);
}

bool ab_phys_add_dynamic(ab_phys_world *w, const ab_phys_dynamic_desc *desc, int *handle,
                         ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        need_ptr(err, "dynamic desc", desc);
        Object &parent = body_at(w, desc->parent, err);
        check_shape(err, &desc->shape, false, w->unit);
        need_range(err, "mass", desc->mass, 1e-9, AB_PHYS_MAX_VALUE);
        need_v3(err, "dynamic position", desc->position, w->unit);
        need_quat(err, "dynamic rotation", desc->rotation);
        need_range(err, "linear_damping", desc->linear_damping, 0, 1);
        need_range(err, "angular_damping", desc->angular_damping, 0, 1);
        check_material(err, &desc->material);
        ab_phys_joint j = desc->joint.set ? desc->joint : ab_phys_joint_default();
        check_joint(err, &j);

        ab_phys_shape shape = shape_to_m(w, &desc->shape);
        std::unique_ptr<Object> o(new Object());
        o->kind = AB_PHYS_DYNAMIC;
        o->id = desc->id;
        o->local = shape_local(&shape);
        o->shape = make_shape(w, &shape);
        btVector3 inertia(0, 0, 0);
        o->shape->calculateLocalInertia(btScalar(desc->mass), inertia);
        btTransform frame = xf(to_m(w, desc->position), desc->rotation);
        btRigidBody::btRigidBodyConstructionInfo ci(btScalar(desc->mass), nullptr,
                                                    o->shape.get(), inertia);
        ci.m_startWorldTransform = frame * o->local;
        ci.m_linearDamping = btScalar(desc->linear_damping);
        ci.m_angularDamping = btScalar(desc->angular_damping);
        std::unique_ptr<btRigidBody> b(new btRigidBody(ci));
        b->setActivationState(DISABLE_DEACTIVATION);
        o->obj.reset(b.release());
        material_in(err, &desc->material, o->obj.get());

        // The joint frame is the body frame at creation, fixed in both bodies.
        btRigidBody *pb = parent.body();
        btTransform in_a = pb->getWorldTransform().inverse() * frame;
        btTransform in_b = o->local.inverse();
        o->joint.reset(new btGeneric6DofSpring2Constraint(*pb, *o->body(), in_a, in_b, RO_XYZ));
        btGeneric6DofSpring2Constraint *c = o->joint.get();
        for (int i = 0; i < 3; i++)
            c->setLimit(i, 0, 0);
        for (int i = 0; i < 3; i++) {
            c->setLimit(3 + i, btScalar(j.lower[i]), btScalar(j.upper[i]));
            bool spring = j.stiffness[i] > 0 || j.damping[i] > 0;
            c->enableSpring(3 + i, spring);
            if (spring) {
                // Bullet's stiffness limiter would cut the reference's 50 to
                // about 37 at 60 Hz for a skirt capsule; the spring is a
                // semi-implicit one, stable far beyond that, so it acts as
                // given. The damping limiter stays on.
                c->setStiffness(3 + i, btScalar(j.stiffness[i]), false);
                c->setDamping(3 + i, btScalar(j.damping[i]));
                c->setEquilibriumPoint(3 + i, 0);
            }
        }
        w->objects.reserve(w->objects.size() + 1);
        int h = push_object(w, std::move(o), G_DYNAMIC, M_DYNAMIC);
        w->world->addConstraint(w->objects.back()->joint.get(), true);
        if (handle)
            *handle = h;
    });
}

bool ab_phys_body_transform(const ab_phys_world *w, int handle, ab_v3 *position,
                            ab_quat *rotation, ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        const Object &o = body_at(w, handle, err);
        btTransform t = body_frame(o);
        if (position)
            *position = from_m(w, av(t.getOrigin()));
        if (rotation)
            *rotation = quat_in(aq(t.getRotation()));
    });
}

bool ab_phys_body_velocity(const ab_phys_world *w, int handle, ab_v3 *linear, ab_v3 *angular,
                           ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        const Object &o = body_at(w, handle, err);
        if (linear)
            *linear = from_m(w, av(o.body()->getLinearVelocity()));
        if (angular)
            *angular = av(o.body()->getAngularVelocity());
    });
}

bool ab_phys_body_angles(const ab_phys_world *w, int handle, double angles[3], ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        need_ptr(err, "angles", angles);
        const Object &o = body_at(w, handle, err);
        if (!o.joint) {
            char what[64];
            snprintf(what, sizeof what, "handle %d", handle);
            fail(err, AB_E_MISMATCH, "%s is not a dynamic body", what);
        }
        btGeneric6DofSpring2Constraint *c = o.joint.get();
        c->calculateTransforms();
        for (int i = 0; i < 3; i++)
            angles[i] = c->getAngle(i);
    });
}

// ------------------------------------------------------------------ queries

bool ab_phys_ray(const ab_phys_world *w, ab_v3 from, ab_v3 to, unsigned mask, ab_phys_hit *hit,
                 ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        need_ptr(err, "hit", hit);
        need_v3(err, "ray start", from, w->unit);
        need_v3(err, "ray end", to, w->unit);
        int m = query_mask(err, mask);
        ab_phys_hit r{};
        r.handle = r.id = -1;
        // The hit is worked out in metres, the point and distance along the
        // caller's own segment.
        ab_v3 d = sub(to, from);
        double l = len(d);
        if (to_m(w, l) > 1e-9) {
            RayCallback cb(w);
            cb.m_collisionFilterGroup = G_QUERY;
            cb.m_collisionFilterMask = m;
            // The default subsimplex cast stops up to ~0.005 short on
            // round shapes; the GJK cast is accurate to Bullet's 0.001.
            cb.m_flags = btTriangleRaycastCallback::kF_UseGjkConvexCastRaytest;
            ray_nearest(w, bv(to_m(w, from)), bv(to_m(w, to)), &cb);
            if (cb.best_handle >= 0 && cb.best <= 1) {
                const Object &o = *w->objects[(size_t)cb.best_handle];
                double f = std::max(0.0, std::min(1.0, (double)cb.best));
                ab_v3 n = norm_or(av(cb.best_normal), scale(d, -1.0 / l));
                if (dot(n, d) > 0)
                    n = scale(n, -1);
                r.found = true;
                r.fraction = f;
                r.distance = f * l;
                r.point = add(from, scale(d, f));
                r.normal = n;
                r.handle = o.handle;
                r.id = o.id;
                r.kind = o.kind;
            }
        }
        *hit = r;
    });
}

bool ab_phys_sphere_query(ab_phys_world *w, ab_v3 centre, double radius, unsigned mask,
                          ab_phys_contact *out, int cap, int *count, ab_err *err)
{
    if (count)
        *count = 0;
    return guard(err, [&] {
        need_ptr(err, "world", w);
        need_v3(err, "sphere centre", centre, w->unit);
        need_range(err, "sphere radius", radius, AB_PHYS_MIN_SIZE, AB_PHYS_MAX_VALUE, w->unit);
        if (cap < 0)
            fail(err, AB_E_RANGE, "%s is negative", "contact capacity");
        if (cap > 0)
            need_ptr(err, "contact array", out);
        int m = query_mask(err, mask);
        double r = to_m(w, radius);
        btSphereShape sphere{btScalar(r)};
        btCollisionObject obj;
        obj.setCollisionShape(&sphere);
        obj.setWorldTransform(btTransform(btQuaternion::getIdentity(), bv(to_m(w, centre))));
        collect_contacts(w, &obj, m, 0.0, r);
        copy_contacts(w, out, cap, count);
    });
}

} // extern "C": C++ helpers need C++ linkage
namespace {

void shape_query(ab_phys_world *w, ab_err *err, const ab_phys_shape *shape, ab_v3 position,
                 ab_quat rotation, unsigned mask)
{
    need_ptr(err, "shape", shape);
    check_shape(err, shape, false, w->unit);
    need_v3(err, "shape position", position, w->unit);
    need_quat(err, "shape rotation", rotation);
    int m = query_mask(err, mask);
    ab_phys_shape sm = shape_to_m(w, shape);
    std::unique_ptr<btCollisionShape> s = make_shape(w, &sm);
    btCollisionObject obj;
    obj.setCollisionShape(s.get());
    obj.setWorldTransform(xf(to_m(w, position), rotation) * shape_local(&sm));
    collect_contacts(w, &obj, m, 0.0, 0.0);
}

} // namespace
extern "C" {

bool ab_phys_shape_contacts(ab_phys_world *w, const ab_phys_shape *shape, ab_v3 position,
                            ab_quat rotation, unsigned mask, ab_phys_contact *out, int cap,
                            int *count, ab_err *err)
{
    if (count)
        *count = 0;
    return guard(err, [&] {
        need_ptr(err, "world", w);
        if (cap < 0)
            fail(err, AB_E_RANGE, "%s is negative", "contact capacity");
        if (cap > 0)
            need_ptr(err, "contact array", out);
        shape_query(w, err, shape, position, rotation, mask);
        copy_contacts(w, out, cap, count);
    });
}

bool ab_phys_penetration(ab_phys_world *w, const ab_phys_shape *shape, ab_v3 position,
                         ab_quat rotation, unsigned mask, double *depth,
                         ab_phys_contact *deepest, ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        shape_query(w, err, shape, position, rotation, mask);
        deepest_of(w, depth, deepest);
    });
}

bool ab_phys_body_penetration(ab_phys_world *w, int handle, unsigned mask, double *depth,
                              ab_phys_contact *deepest, ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        Object &o = body_at(w, handle, err);
        int m = query_mask(err, mask);
        w->scratch.clear();
        if (!o.anchor)
            collect_contacts(w, o.obj.get(), m, 0.0, 0.0);
        deepest_of(w, depth, deepest);
    });
}

// ---------------------------------------------------------------- character

bool ab_phys_character_add(ab_phys_world *w, const ab_phys_character_desc *desc,
                           ab_phys_character **out, ab_err *err)
{
    if (out)
        *out = nullptr;
    return guard(err, [&] {
        need_ptr(err, "world", w);
        need_ptr(err, "out", out);
        need_ptr(err, "character desc", desc);
        const double unit = w->unit;
        need_range(err, "character radius", desc->radius, AB_PHYS_MIN_SIZE, AB_PHYS_MAX_VALUE,
                   unit);
        double radius = to_m(w, desc->radius);
        need_range(err, "character height", desc->height, 2 * radius, AB_PHYS_MAX_VALUE, unit);
        need_v3(err, "character position", desc->position, unit);
        if (desc->step_height != 0)
            need_range(err, "character step_height", desc->step_height, 0, desc->height * 0.5);
        if (desc->max_slope != 0)
            need_range(err, "character max_slope", desc->max_slope, 1e-3, AB_PI / 2 - 1e-3);
        if (desc->skin != 0)
            need_range(err, "character skin", desc->skin, 1e-6, radius * 0.5, unit);
        std::unique_ptr<ab_phys_character> c(new ab_phys_character());
        c->w = w;
        c->radius = radius;
        c->height = to_m(w, desc->height);
        c->step_h = desc->step_height != 0 ? to_m(w, desc->step_height) : 0.5 * radius;
        double slope = desc->max_slope != 0 ? desc->max_slope : AB_PI / 4;
        c->cos_slope = std::cos(slope);
        c->tan_slope = std::min(10.0, std::tan(slope));
        c->skin = desc->skin != 0 ? to_m(w, desc->skin) : std::max(0.002, 0.01 * radius);
        c->skin = std::min(c->skin, 0.5 * radius);
        btScalar r = btScalar(radius);
        btScalar cyl = btScalar(c->height - 2 * radius);
        if (w->up_axis == 2)
            c->shape.reset(new btCapsuleShapeZ(r, cyl));
        else
            c->shape.reset(new btCapsuleShape(r, cyl));
        c->foot = to_m(w, desc->position);
        ground_probe(c.get());
        w->characters.reserve(w->characters.size() + 1);
        *out = c.get();
        w->characters.push_back(std::move(c));
    });
}

bool ab_phys_character_move(ab_phys_world *w, ab_phys_character *c, ab_v3 velocity,
                            double jump_speed, ab_phys_character_state *state, ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        need_ptr(err, "character", c);
        if (c->w != w)
            fail(err, AB_E_MISMATCH, "%s belongs to another world", "character");
        need_v3(err, "character velocity", velocity, w->unit);
        need_range(err, "jump speed", jump_speed, 0, AB_PHYS_MAX_VALUE, w->unit);
        ab_v3 foot = c->foot;
        double vy = c->vy;
        ab_phys_character_state st = c->st;
        character_move(c, to_m(w, velocity), to_m(w, jump_speed));
        if (!ab_v3_finite(c->st.position) || !ab_v3_finite(c->st.velocity) ||
            !std::isfinite(c->vy) || std::fabs(c->vy) > AB_PHYS_MAX_VALUE) {
            c->foot = foot;
            c->vy = vy;
            c->st = st;
            fail(err, AB_E_FAILED, "%s state is not finite", "character");
        }
        if (state)
            ab_phys_character_get(c, state);
    });
}

void ab_phys_character_get(const ab_phys_character *c, ab_phys_character_state *state)
{
    const ab_phys_world *w = c->w;
    *state = c->st;
    state->position = from_m(w, c->st.position);
    state->velocity = from_m(w, c->st.velocity);
    state->vertical_speed = from_m(w, c->st.vertical_speed);
    state->impact_speed = from_m(w, c->st.impact_speed);
}

bool ab_phys_character_teleport(ab_phys_world *w, ab_phys_character *c, ab_v3 position,
                                ab_err *err)
{
    return guard(err, [&] {
        need_ptr(err, "world", w);
        need_ptr(err, "character", c);
        if (c->w != w)
            fail(err, AB_E_MISMATCH, "%s belongs to another world", "character");
        need_v3(err, "character position", position, w->unit);
        c->foot = to_m(w, position);
        ground_probe(c);
    });
}

} // extern "C"
