// The llvmpipe peer of `cellframe bench raster`: the cases of raster_bench.cpp drawn through EGL
// surfaceless (EGL_MESA_platform_surfaceless + EGL_KHR_surfaceless_context, no config, no
// pbuffer) into framebuffer objects with desktop GL 3.3 core. Built only when CMake finds EGL
// and OpenGL (CELLFRAME_HAVE_GL_PEER); raster_peer.cpp has the stand-in otherwise.
#define GL_GLEXT_PROTOTYPES 1
#define EGL_EGLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "bench/raster_bench.h"
#include "raster_scene.h"

namespace cf::bench {
namespace {

using scene::kH;
using scene::kW;

cf::Error glError(std::string what, std::string why) { return cf::Error{std::move(what), "llvmpipe peer", std::move(why), cf::ExitCode::kBadInput}; }

// ---- EGL ----------------------------------------------------------------------------------------

class Context {
public:
    ~Context() {
        if (m_display != EGL_NO_DISPLAY) {
            eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
            if (m_context != EGL_NO_CONTEXT) eglDestroyContext(m_display, m_context);
            eglTerminate(m_display);
        }
    }

    cf::Status create() {
        const char* clientExt = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
        if (!clientExt || !std::strstr(clientExt, "EGL_MESA_platform_surfaceless"))
            return glError("no EGL surfaceless platform", "EGL_MESA_platform_surfaceless is not offered (is Mesa's libegl-mesa0 installed?)");
        auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
        if (!getPlatformDisplay) return glError("no EGL surfaceless platform", "eglGetPlatformDisplayEXT is missing");
        m_display = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (m_display == EGL_NO_DISPLAY) return glError("cannot open the EGL surfaceless display", eglErrorName());
        EGLint major = 0, minor = 0;
        if (!eglInitialize(m_display, &major, &minor)) {
            const std::string why = eglErrorName();
            m_display = EGL_NO_DISPLAY;
            return glError("cannot initialise EGL", why);
        }
        const char* ext = eglQueryString(m_display, EGL_EXTENSIONS);
        if (!ext || !std::strstr(ext, "EGL_KHR_surfaceless_context") || !std::strstr(ext, "EGL_KHR_no_config_context"))
            return glError("EGL lacks a surfaceless context", "EGL_KHR_surfaceless_context and EGL_KHR_no_config_context are needed");
        if (!eglBindAPI(EGL_OPENGL_API)) return glError("EGL has no desktop OpenGL", eglErrorName());
        const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                     EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
        m_context = eglCreateContext(m_display, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attributes);
        if (m_context == EGL_NO_CONTEXT) return glError("cannot create a GL 3.3 core context", eglErrorName());
        if (!eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, m_context))
            return glError("cannot make the GL context current without a surface", eglErrorName());
        const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
        if (!renderer || !std::strstr(renderer, "llvmpipe"))
            return glError("the GL renderer is not llvmpipe", std::string("got '") + (renderer ? renderer : "?") +
                                                                  "' (set LIBGL_ALWAYS_SOFTWARE=1 GALLIUM_DRIVER=llvmpipe)");
        m_renderer = renderer;
        return {};
    }

    const std::string& renderer() const { return m_renderer; }

private:
    static std::string eglErrorName() {
        char buf[32];
        std::snprintf(buf, sizeof buf, "EGL error 0x%04x", static_cast<unsigned>(eglGetError()));
        return buf;
    }

    EGLDisplay m_display = EGL_NO_DISPLAY;
    EGLContext m_context = EGL_NO_CONTEXT;
    std::string m_renderer;
};

// ---- programs -----------------------------------------------------------------------------------
// The GLSL twins of raster_bench.cpp's programs: the same arithmetic per fragment.

constexpr const char* kGridVs = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
uniform mat4 mvp;
uniform mat3 viewRotation;
out vec3 vNormal;
out vec2 vUv;
void main() {
    gl_Position = mvp * vec4(position, 1.0);
    vNormal = viewRotation * normal;
    vUv = uv;
}
)";

// RT0 ambient light + intensity, RT1 normal.xy, RT2 specular constants, RT3 albedo.
constexpr const char* kGbufferFs = R"(#version 330 core
in vec3 vNormal;
in vec2 vUv;
uniform vec4 specular;
layout(location = 0) out vec4 rt0;
layout(location = 1) out vec4 rt1;
layout(location = 2) out vec4 rt2;
layout(location = 3) out vec4 rt3;
void main() {
    float u = vUv.x, v = vUv.y;
    float checker = ((int(floor(u * 16.0)) + int(floor(v * 16.0))) & 1) != 0 ? 0.8 : 0.35;
    vec3 albedo = vec3(checker, checker * (0.5 + 0.5 * u), checker * (0.5 + 0.5 * v));
    rt0 = vec4(albedo * 0.15, 0.1);
    rt1 = vec4(vNormal.xy * 0.5 + 0.5, 0.0, 1.0);
    rt2 = specular;
    rt3 = vec4(albedo, 1.0);
}
)";

// The null program: depth and stencil only.
constexpr const char* kNullFs = R"(#version 330 core
void main() {}
)";

// The texture coordinate addresses GL's rows (row 0 at the bottom); `uv` is the RSX's screen
// coordinate (v = 0 at the top) that the shading arithmetic uses.
constexpr const char* kFullscreenVs = R"(#version 330 core
layout(location = 0) in vec2 position;
out vec2 vTex;
void main() {
    gl_Position = vec4(position, 0.0, 1.0);
    vTex = position * 0.5 + 0.5;
}
)";

constexpr const char* kSunFsHead = R"(#version 330 core
in vec2 vTex;
uniform sampler2D rt1;
uniform sampler2D rt2;
uniform sampler2D rt3;
uniform sampler2D depthMap;
uniform sampler2DShadow shadowMap;
uniform vec4 c[6];
out vec4 color;
const vec2 kPoisson[12] = vec2[12](vec2(-0.326, -0.406), vec2(-0.840, -0.074), vec2(-0.696, 0.457), vec2(-0.203, 0.621),
                                   vec2(0.962, -0.195), vec2(0.473, -0.480), vec2(0.519, 0.767), vec2(0.185, -0.893),
                                   vec2(0.507, 0.064), vec2(0.896, 0.412), vec2(-0.322, -0.933), vec2(-0.792, -0.598));
)";

constexpr const char* kSunFsBody = R"(
void main() {
    vec2 uv = vec2(vTex.x, 1.0 - vTex.y);
    vec4 g1 = texture(rt1, vTex);
    vec4 g2 = texture(rt2, vTex);
    vec4 g3 = texture(rt3, vTex);
    float depth = texture(depthMap, vTex).r;
    vec3 L = c[0].xyz;
    vec3 col = c[1].xyz;
    vec4 ip = c[2];
    float zn = depth * 2.0 - 1.0;
    float vz = ip.w / (zn + ip.z);
    vec3 pos = vec3((uv.x * 2.0 - 1.0) * ip.x * -vz, (1.0 - uv.y * 2.0) * ip.y * -vz, vz);
    float shadow = 1.0;
#ifdef PCF
    vec4 p4 = vec4(pos, 1.0);
    vec3 s = vec3(dot(c[3], p4), dot(c[4], p4), dot(c[5], p4));
    shadow = 0.0;
    for (int i = 0; i < 12; ++i) shadow += texture(shadowMap, vec3(s.xy + kPoisson[i] / 1024.0, s.z)) / 12.0;
#endif
    vec3 n = vec3(g1.x * 2.0 - 1.0, g1.y * 2.0 - 1.0, 0.0);
    n.z = sqrt(max(0.0, 1.0 - n.x * n.x - n.y * n.y));
    float len = length(pos) + 1e-6;
    vec3 V = -pos / len;
    vec3 H = L + V;
    H /= length(H) + 1e-6;
    float ndl = max(0.0, dot(n, L));
    float ndh = max(0.0, dot(n, H));
    float ndv = max(1e-3, dot(n, V));
    float rough = 0.2 + 0.6 * g2.x, a2 = rough * rough * rough * rough;
    float d = ndh * ndh * (a2 - 1.0) + 1.0;
    float D = a2 / (3.14159265 * d * d);
    float k = rough * rough / 2.0, Gv = ndv / (ndv * (1.0 - k) + k), Gl = ndl / (ndl * (1.0 - k) + k);
    float F = 0.04 + 0.96 * pow(1.0 - max(0.0, dot(V, H)), 5.0);
    float spec = D * Gv * Gl * F / (4.0 * ndv * max(ndl, 1e-3)) * g2.y;
    color = vec4((g3.rgb * ndl + spec * ndl) * col * shadow, 0.0);
}
)";

constexpr const char* kSphereVs = R"(#version 330 core
layout(location = 0) in vec3 position;
uniform mat4 mvp;
void main() { gl_Position = mvp * vec4(position, 1.0); }
)";

// Point light: normal and albedo at the pixel, attenuation from the light's screen position.
constexpr const char* kLightFs = R"(#version 330 core
uniform sampler2D rt1;
uniform sampler2D rt3;
uniform vec4 c[2];
out vec4 color;
void main() {
    vec2 tex = gl_FragCoord.xy / vec2(1280.0, 720.0);
    vec2 uv = vec2(tex.x, 1.0 - tex.y);
    vec4 g1 = texture(rt1, tex);
    vec4 g3 = texture(rt3, tex);
    float dx = (uv.x - c[0].x) * 16.0, dy = (uv.y - c[0].y) * 9.0;
    float att = max(0.0, 1.0 - (dx * dx + dy * dy) / (c[0].w * c[0].w));
    float n = g1.x * 0.5 + 0.5;
    color = vec4(g3.rgb * att * n * c[1].rgb, 0.0);
}
)";

cf::Result<GLuint> compile(GLenum type, const std::string& source, const char* name) {
    const GLuint s = glCreateShader(type);
    const char* text = source.c_str();
    glShaderSource(s, 1, &text, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048] = {};
        glGetShaderInfoLog(s, sizeof log, nullptr, log);
        return glError(std::string("cannot compile shader ") + name, log);
    }
    return s;
}

cf::Result<GLuint> link(const std::string& vs, const std::string& fs, const char* name) {
    auto v = compile(GL_VERTEX_SHADER, vs, name);
    if (!v) return v.error();
    auto f = compile(GL_FRAGMENT_SHADER, fs, name);
    if (!f) return f.error();
    const GLuint p = glCreateProgram();
    glAttachShader(p, *v);
    glAttachShader(p, *f);
    glLinkProgram(p);
    glDeleteShader(*v);
    glDeleteShader(*f);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[2048] = {};
        glGetProgramInfoLog(p, sizeof log, nullptr, log);
        return glError(std::string("cannot link program ") + name, log);
    }
    return p;
}

// ---- resources ----------------------------------------------------------------------------------

struct Mesh {
    GLuint vao = 0;
    GLsizei indexCount = 0;
};

Mesh upload(const scene::Geometry& g, bool grid) {
    Mesh m;
    GLuint buffers[2];
    glGenVertexArrays(1, &m.vao);
    glGenBuffers(2, buffers);
    glBindVertexArray(m.vao);
    glBindBuffer(GL_ARRAY_BUFFER, buffers[0]);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(g.vertices.size() * 4), g.vertices.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, buffers[1]);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(g.indices.size() * 4), g.indices.data(), GL_STATIC_DRAW);
    if (grid) {
        const GLsizei stride = 32;
        glEnableVertexAttribArray(0);
        glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(0));
        glEnableVertexAttribArray(1);
        glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(12));
        glEnableVertexAttribArray(2);
        glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(24));
    } else {
        glEnableVertexAttribArray(0);
        glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 12, reinterpret_cast<const void*>(0));
    }
    glBindVertexArray(0);
    m.indexCount = static_cast<GLsizei>(g.indices.size());
    return m;
}

GLuint texture2D(GLenum internalFormat, GLenum format, GLenum type, GLsizei w, GLsizei h, const void* data = nullptr,
                 GLenum filter = GL_NEAREST) {
    GLuint t = 0;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexImage2D(GL_TEXTURE_2D, 0, static_cast<GLint>(internalFormat), w, h, 0, format, type, data);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, static_cast<GLint>(filter));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, static_cast<GLint>(filter));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    return t;
}

GLuint renderbuffer(GLsizei samples, GLenum format) {
    GLuint r = 0;
    glGenRenderbuffers(1, &r);
    glBindRenderbuffer(GL_RENDERBUFFER, r);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, static_cast<GLsizei>(kW), static_cast<GLsizei>(kH));
    return r;
}

cf::Status complete(GLuint fbo, const char* name) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    const GLenum s = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (s != GL_FRAMEBUFFER_COMPLETE) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "status 0x%04x", static_cast<unsigned>(s));
        return glError(std::string("framebuffer ") + name + " is incomplete", buf);
    }
    return {};
}

const GLenum kDrawBuffers[4] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2, GL_COLOR_ATTACHMENT3};

struct Peer {
    // Programs.
    GLuint gbuffer = 0, depthOnly = 0, sun = 0, sunPcf = 0, lightMark = 0, light = 0;
    // 1x G-buffer (4 RGBA8 + D24S8, textures the post passes read), the depth-only target, the
    // 2x and 4x G-buffers (renderbuffers), the resolve targets, the sun / light accumulation target.
    GLuint rt[4] = {}, zeta = 0, resolve[4] = {}, sunOut = 0, shadowMap = 0;
    GLuint fboGbuffer = 0, fboDepth = 0, fboMsaa[5] = {} /* by sample count */, fboResolve = 0, fboSun = 0, fboLights = 0;
    std::vector<Mesh> layers;  // 17
    uint64_t layerTriangles[scene::kLayers17] = {};
    Mesh sphere, fullscreen;
    std::vector<scene::Light> lights;
    GLuint query = 0;
};

cf::Status setup(Peer& p) {
    auto prog = [](const std::string& vs, const std::string& fs, const char* name, GLuint& out) -> cf::Status {
        auto r = link(vs, fs, name);
        if (!r) return r.error();
        out = *r;
        return {};
    };
    const std::string sunFs = std::string(kSunFsHead) + kSunFsBody, sunPcfFs = std::string(kSunFsHead) + "#define PCF 1\n" + kSunFsBody;
    for (cf::Status s : {prog(kGridVs, kGbufferFs, "gbuffer", p.gbuffer), prog(kGridVs, kNullFs, "depth", p.depthOnly),
                         prog(kFullscreenVs, sunFs, "sun", p.sun), prog(kFullscreenVs, sunPcfFs, "sun-pcf12", p.sunPcf),
                         prog(kSphereVs, kNullFs, "light mark", p.lightMark), prog(kSphereVs, kLightFs, "point light", p.light)})
        if (!s) return s;

    const glm::mat4 proj = scene::projection();
    const float viewRotation[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (GLuint g : {p.gbuffer, p.depthOnly}) {
        glUseProgram(g);
        glUniformMatrix4fv(glGetUniformLocation(g, "mvp"), 1, GL_FALSE, &proj[0][0]);
        glUniformMatrix3fv(glGetUniformLocation(g, "viewRotation"), 1, GL_FALSE, viewRotation);
    }
    glUseProgram(p.gbuffer);
    glUniform4fv(glGetUniformLocation(p.gbuffer, "specular"), 1, scene::kGbufferConstants);
    const std::vector<float> sc = scene::sunConstants();
    for (GLuint s : {p.sun, p.sunPcf}) {
        glUseProgram(s);
        glUniform1i(glGetUniformLocation(s, "rt1"), 1);
        glUniform1i(glGetUniformLocation(s, "rt2"), 2);
        glUniform1i(glGetUniformLocation(s, "rt3"), 3);
        glUniform1i(glGetUniformLocation(s, "depthMap"), 4);
        glUniform1i(glGetUniformLocation(s, "shadowMap"), 5);
        glUniform4fv(glGetUniformLocation(s, "c"), 6, sc.data());
    }
    glUseProgram(p.light);
    glUniform1i(glGetUniformLocation(p.light, "rt1"), 1);
    glUniform1i(glGetUniformLocation(p.light, "rt3"), 3);
    glUseProgram(0);

    // Targets.
    for (GLuint& t : p.rt) t = texture2D(GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, kW, kH);
    p.zeta = texture2D(GL_DEPTH24_STENCIL8, GL_DEPTH_STENCIL, GL_UNSIGNED_INT_24_8, kW, kH);
    for (GLuint& t : p.resolve) t = texture2D(GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, kW, kH);
    p.sunOut = texture2D(GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, kW, kH);
    {
        std::vector<float> sm(size_t{scene::kShadowSize} * scene::kShadowSize);
        for (uint32_t y = 0; y < scene::kShadowSize; ++y)
            for (uint32_t x = 0; x < scene::kShadowSize; ++x) sm[size_t{y} * scene::kShadowSize + x] = static_cast<float>(scene::shadowDepth(x));
        p.shadowMap = texture2D(GL_DEPTH_COMPONENT24, GL_DEPTH_COMPONENT, GL_FLOAT, scene::kShadowSize, scene::kShadowSize, sm.data(), GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    }

    glGenFramebuffers(1, &p.fboGbuffer);
    glBindFramebuffer(GL_FRAMEBUFFER, p.fboGbuffer);
    for (int i = 0; i < 4; ++i) glFramebufferTexture2D(GL_FRAMEBUFFER, kDrawBuffers[i], GL_TEXTURE_2D, p.rt[i], 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_TEXTURE_2D, p.zeta, 0);
    glDrawBuffers(4, kDrawBuffers);
    if (cf::Status s = complete(p.fboGbuffer, "gbuffer"); !s) return s;

    glGenFramebuffers(1, &p.fboDepth);
    glBindFramebuffer(GL_FRAMEBUFFER, p.fboDepth);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_TEXTURE_2D, p.zeta, 0);
    glDrawBuffer(GL_NONE);
    glReadBuffer(GL_NONE);
    if (cf::Status s = complete(p.fboDepth, "depth"); !s) return s;

    // llvmpipe offers 1 and 4 samples only (a request for 2 gets 4): the RSX side's 2x case has no twin.
    for (GLsizei samples : {4}) {
        GLuint& fbo = p.fboMsaa[samples];
        glGenFramebuffers(1, &fbo);
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        for (int i = 0; i < 4; ++i) glFramebufferRenderbuffer(GL_FRAMEBUFFER, kDrawBuffers[i], GL_RENDERBUFFER, renderbuffer(samples, GL_RGBA8));
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, renderbuffer(samples, GL_DEPTH24_STENCIL8));
        glDrawBuffers(4, kDrawBuffers);
        if (cf::Status s = complete(fbo, "msaa4"); !s) return s;
        GLint got = 0;
        glGetIntegerv(GL_SAMPLES, &got);
        if (got != samples) return glError("the MSAA framebuffer has the wrong sample count", std::to_string(got) + " samples");
    }

    glGenFramebuffers(1, &p.fboResolve);
    glBindFramebuffer(GL_FRAMEBUFFER, p.fboResolve);
    for (int i = 0; i < 4; ++i) glFramebufferTexture2D(GL_FRAMEBUFFER, kDrawBuffers[i], GL_TEXTURE_2D, p.resolve[i], 0);
    if (cf::Status s = complete(p.fboResolve, "resolve"); !s) return s;

    // The sun reads the depth it would otherwise have attached (depth test off on both sides).
    glGenFramebuffers(1, &p.fboSun);
    glBindFramebuffer(GL_FRAMEBUFFER, p.fboSun);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, p.sunOut, 0);
    glDrawBuffer(GL_COLOR_ATTACHMENT0);
    if (cf::Status s = complete(p.fboSun, "sun"); !s) return s;

    glGenFramebuffers(1, &p.fboLights);
    glBindFramebuffer(GL_FRAMEBUFFER, p.fboLights);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, p.sunOut, 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_TEXTURE_2D, p.zeta, 0);
    glDrawBuffer(GL_COLOR_ATTACHMENT0);
    if (cf::Status s = complete(p.fboLights, "lights"); !s) return s;
    glBindFramebuffer(GL_FRAMEBUFFER, 0);

    // Geometry.
    for (int i = 0; i < scene::kLayers17; ++i) {
        const scene::Geometry g = scene::gridLayer(i);
        p.layerTriangles[i] = g.indices.size() / 3;
        p.layers.push_back(upload(g, true));
    }
    p.sphere = upload(scene::sphere(), false);
    {
        scene::Geometry tri;
        tri.vertices = {-1, -1, 3, -1, -1, 3};
        tri.indices = {0, 1, 2};
        GLuint buffer = 0;
        glGenVertexArrays(1, &p.fullscreen.vao);
        glGenBuffers(1, &buffer);
        glBindVertexArray(p.fullscreen.vao);
        glBindBuffer(GL_ARRAY_BUFFER, buffer);
        glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(tri.vertices.size() * 4), tri.vertices.data(), GL_STATIC_DRAW);
        glEnableVertexAttribArray(0);
        glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 8, reinterpret_cast<const void*>(0));
        glBindVertexArray(0);
        p.fullscreen.indexCount = 3;
    }
    p.lights = scene::lights();
    glGenQueries(1, &p.query);
    glViewport(0, 0, kW, kH);
    if (const GLenum e = glGetError(); e != GL_NO_ERROR) return glError("GL setup failed", "glGetError 0x" + std::to_string(e));
    return {};
}

// ---- the frames ---------------------------------------------------------------------------------

// Clear of the targets + D24S8 (depth 1, stencil 0), grid state, the layers. Returns triangles.
uint64_t gbufferFrame(Peer& p, GLuint fbo, GLuint program, int layers, bool frontToBack) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glDisable(GL_BLEND);
    glDisable(GL_STENCIL_TEST);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDepthMask(GL_TRUE);
    glStencilMask(0xFF);
    glClearColor(0, 0, 0, 0);
    glClearDepth(1.0);
    glClearStencil(0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
    glUseProgram(program);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glFrontFace(GL_CCW);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    uint64_t triangles = 0;
    glBeginQuery(GL_SAMPLES_PASSED, p.query);
    for (int k = 0; k < layers; ++k) {
        const int i = frontToBack ? k : layers - 1 - k;
        glBindVertexArray(p.layers[static_cast<size_t>(i)].vao);
        glDrawElements(GL_TRIANGLES, p.layers[static_cast<size_t>(i)].indexCount, GL_UNSIGNED_INT, nullptr);
        triangles += p.layerTriangles[i];
    }
    glEndQuery(GL_SAMPLES_PASSED);
    return triangles;
}

// The NV3089 resolve's twin: each 4x target averaged into a 1x one.
uint64_t resolveFrame(Peer& p) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, p.fboMsaa[4]);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, p.fboResolve);
    for (int t = 0; t < 4; ++t) {
        glReadBuffer(kDrawBuffers[t]);
        GLenum draw[4] = {GL_NONE, GL_NONE, GL_NONE, GL_NONE};
        draw[t] = kDrawBuffers[t];
        glDrawBuffers(4, draw);
        glBlitFramebuffer(0, 0, kW, kH, 0, 0, kW, kH, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    return 0;
}

void bindGbufferTextures(const Peer& p, bool depth) {
    for (GLuint u = 1; u <= 3; ++u) {
        glActiveTexture(GL_TEXTURE0 + u);
        glBindTexture(GL_TEXTURE_2D, p.rt[u]);
    }
    glActiveTexture(GL_TEXTURE4);
    glBindTexture(GL_TEXTURE_2D, depth ? p.zeta : 0);
    glActiveTexture(GL_TEXTURE5);
    glBindTexture(GL_TEXTURE_2D, p.shadowMap);
    glActiveTexture(GL_TEXTURE0);
}

uint64_t sunFrame(Peer& p, bool pcf) {
    glBindFramebuffer(GL_FRAMEBUFFER, p.fboSun);
    bindGbufferTextures(p, true);
    glUseProgram(pcf ? p.sunPcf : p.sun);
    glDisable(GL_CULL_FACE);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_STENCIL_TEST);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glBeginQuery(GL_SAMPLES_PASSED, p.query);
    glBindVertexArray(p.fullscreen.vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glEndQuery(GL_SAMPLES_PASSED);
    return 1;
}

// 100 lights: mark (back faces behind the geometry, GEQUAL, stencil := 1), shade (front faces,
// LEQUAL, stencil EQUAL 1, reset to 0 as shaded, additive).
uint64_t lightsFrame(Peer& p) {
    glBindFramebuffer(GL_FRAMEBUFFER, p.fboLights);
    bindGbufferTextures(p, false);
    glEnable(GL_CULL_FACE);
    glFrontFace(GL_CCW);
    glEnable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    glEnable(GL_STENCIL_TEST);
    glStencilMask(0xFF);
    glBlendFunc(GL_ONE, GL_ONE);
    glBindVertexArray(p.sphere.vao);
    const GLint markMvp = glGetUniformLocation(p.lightMark, "mvp"), lightMvp = glGetUniformLocation(p.light, "mvp"),
                lightC = glGetUniformLocation(p.light, "c");
    uint64_t triangles = 0;
    glBeginQuery(GL_SAMPLES_PASSED, p.query);
    for (const scene::Light& l : p.lights) {
        glUseProgram(p.lightMark);
        glUniformMatrix4fv(markMvp, 1, GL_FALSE, &l.mvp[0][0]);
        glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);  // the null program writes no colour
        glCullFace(GL_FRONT);
        glDepthFunc(GL_GEQUAL);
        glStencilFunc(GL_ALWAYS, 1, 0xFF);
        glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
        glDisable(GL_BLEND);
        glDrawElements(GL_TRIANGLES, p.sphere.indexCount, GL_UNSIGNED_INT, nullptr);
        glUseProgram(p.light);
        glUniformMatrix4fv(lightMvp, 1, GL_FALSE, &l.mvp[0][0]);
        glUniform4fv(lightC, 2, l.constants);
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
        glCullFace(GL_BACK);
        glDepthFunc(GL_LEQUAL);
        glStencilFunc(GL_EQUAL, 1, 0xFF);
        glStencilOp(GL_KEEP, GL_KEEP, GL_ZERO);
        glEnable(GL_BLEND);
        glDrawElements(GL_TRIANGLES, p.sphere.indexCount, GL_UNSIGNED_INT, nullptr);
        triangles += 2 * static_cast<uint64_t>(p.sphere.indexCount / 3);
    }
    glEndQuery(GL_SAMPLES_PASSED);
    glDepthMask(GL_TRUE);
    glDisable(GL_STENCIL_TEST);
    glDisable(GL_BLEND);
    return triangles;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
}

}  // namespace

bool rasterPeerBuilt() { return true; }

cf::Result<std::vector<RasterPeerResult>> runRasterPeerInProcess(uint32_t repetitions, const std::string& only) {
    Context context;
    if (cf::Status s = context.create(); !s) return s.error();
    Peer p;
    if (cf::Status s = setup(p); !s) return s.error();

    std::vector<RasterPeerResult> results;
    std::vector<std::string> names;
    for (const RasterCase& c : kRasterCases) names.emplace_back(c.name);
    for (const std::string& name : names) {
        if (!only.empty() && only != name) continue;
        // Setup not timed, as on the RSX side: the G-buffers the post passes read.
        if (name == "resolve-msaa4") gbufferFrame(p, p.fboMsaa[4], p.gbuffer, scene::kLayers4, false);
        else if (name == "sun" || name == "sun-pcf12" || name == "lights-100") gbufferFrame(p, p.fboGbuffer, p.gbuffer, scene::kLayers4, false);
        glFinish();
        std::function<uint64_t()> frame;
        if (name == "gbuffer-240k") frame = [&] { return gbufferFrame(p, p.fboGbuffer, p.gbuffer, scene::kLayers4, false); };
        else if (name == "gbuffer-240k-f2b") frame = [&] { return gbufferFrame(p, p.fboGbuffer, p.gbuffer, scene::kLayers4, true); };
        else if (name == "depth-240k") frame = [&] { return gbufferFrame(p, p.fboDepth, p.depthOnly, scene::kLayers4, false); };
        else if (name == "gbuffer-1m") frame = [&] { return gbufferFrame(p, p.fboGbuffer, p.gbuffer, scene::kLayers17, false); };
        else if (name == "gbuffer-240k-msaa4") frame = [&] { return gbufferFrame(p, p.fboMsaa[4], p.gbuffer, scene::kLayers4, false); };
        else if (name == "resolve-msaa4") frame = [&] { return resolveFrame(p); };
        else if (name == "sun") frame = [&] { return sunFrame(p, false); };
        else if (name == "sun-pcf12") frame = [&] { return sunFrame(p, true); };
        else if (name == "lights-100") frame = [&] { return lightsFrame(p); };
        else continue;
        const bool counted = name != "resolve-msaa4";
        auto timed = [&](uint64_t& triangles, uint64_t& samples) {
            glFinish();
            const auto t0 = std::chrono::steady_clock::now();
            triangles = frame();
            glFinish();
            const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
            GLuint64 passed = 0;
            if (counted) glGetQueryObjectui64v(p.query, GL_QUERY_RESULT, &passed);
            samples = passed;
            return ms;
        };
        uint64_t triangles = 0, samples = 0, samplesSum = 0;
        timed(triangles, samples);  // warm-up: llvmpipe compiles each shader variant at its first draw
        std::vector<double> ms;
        for (uint32_t r = 0; r < std::max(1u, repetitions); ++r) {
            ms.push_back(timed(triangles, samples));
            samplesSum += samples;
        }
        if (const GLenum e = glGetError(); e != GL_NO_ERROR) return glError("GL error in case " + name, "glGetError 0x" + std::to_string(e));
        RasterPeerResult r;
        r.name = name;
        r.msMedian = median(ms);
        r.msMin = *std::min_element(ms.begin(), ms.end());
        r.triangles = triangles;
        r.samplesPassed = samplesSum / ms.size();
        results.push_back(r);
    }
    return results;
}

}  // namespace cf::bench
