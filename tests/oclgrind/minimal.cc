// The smallest kernels that show what Oclgrind 21.10 gets wrong, so that a report or a value
// from it can be told apart from a defect of ours (tests/oclgrind/run.sh, docs/opencl.md). Plain
// OpenCL C API; the first device of the first platform whose name holds argv[2] (any platform
// when there is none): run it as it is (PoCL, Intel) and under `oclgrind`.
//   oclgrind_minimal negated-compare   -(v > 1.5f) per lane of a float8: OpenCL C 1.2 s6.3(d)
//       makes each true lane of a vector comparison -1 (all bits set), so its negation is 1.
//       Prints the lanes; exit 0 when they are 1 and 0, 1 when not. Clang emits the negation as
//       `zext <8 x i1>`; Oclgrind evaluates that as 255 per true lane (PoCL and Intel: 1).
//   oclgrind_minimal use-host-ptr      reads a buffer made with CL_MEM_USE_HOST_PTR in kernel
//       from_use_host_ptr and one made with CL_MEM_COPY_HOST_PTR in from_copy_host_ptr, both
//       from the same initialised host array, and branches on the value. Exit 0 when both
//       kernels give the right answer. Under `oclgrind --uninitialized` the first one is reported
//       ("uninitialized value") and the second is not: the simulator does not mark memory that
//       it takes from the host pointer as initialised.
//   oclgrind_minimal vector-literal    stores (float4)(a, b, a, b) through a float4 pointer in
//       kernel from_literal and with vstore4 in from_vstore4. Under `oclgrind --uninitialized`
//       the first is reported ("Uninitialized value written to global memory"), the second is
//       not; both write the right values.
//   oclgrind_minimal vector-loop       adds 0.5 to a float4 nineteen times in a loop. Right
//       everywhere; `oclgrind --uninitialized` dies of SIGSEGV in
//       oclgrind::Uninitialized::instructionExecuted (any vector value carried round a loop:
//       the per-item features kernel's float8 sums, the advection kernel's float3 position).
#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {

const char* kSource = R"CL(
__kernel void negated_compare(__global const float* x, __global int* out) {
    vstore8(-(vload8(0, x) > 1.5f), 0, out);
}
__kernel void from_use_host_ptr(__global const float* x, __global int* out) {
    const size_t i = get_global_id(0);
    out[i] = x[i] > 0.5f ? 1 : 2;
}
__kernel void from_literal(__global const float* x, __global int* out) {
    const float a = x[0] * 2.0f, b = x[1] + 1.0f;
    ((__global float4*)out)[0] = (float4)(a, b, a, b);
}
__kernel void from_vstore4(__global const float* x, __global int* out) {
    const float a = x[0] * 2.0f, b = x[1] + 1.0f;
    vstore4((float4)(a, b, a, b), 0, (__global float*)out);
}
__kernel void vector_loop(__global const float* x, __global int* out) {
    float4 p = vload4(0, x);
    for (int s = 1; s < 20; ++s) p += (float4)(0.5f);
    ((__global float*)out)[0] = p.x + p.y + p.z + p.w;
}
__kernel void from_copy_host_ptr(__global const float* x, __global int* out) {
    const size_t i = get_global_id(0);
    out[i] = x[i] > 0.5f ? 1 : 2;
}
)CL";

int fail(const char* what, cl_int err) {
    std::fprintf(stderr, "oclgrind_minimal: %s failed (%d)\n", what, err);
    return 2;
}

} // namespace

int main(int argc, char** argv) {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode != "negated-compare" && mode != "use-host-ptr" && mode != "vector-literal" &&
        mode != "vector-loop") {
        std::fprintf(
            stderr,
            "usage: oclgrind_minimal negated-compare|use-host-ptr|vector-literal|vector-loop [PLATFORM]\n");
        return 2;
    }
    cl_platform_id platforms[16];
    cl_uint count = 0;
    cl_int err = clGetPlatformIDs(16, platforms, &count);
    if (err) return fail("clGetPlatformIDs", err);
    cl_platform_id platform = nullptr;
    char name[256] = {};
    for (cl_uint p = 0; p < count && !platform; ++p) {
        clGetPlatformInfo(platforms[p], CL_PLATFORM_NAME, sizeof name - 1, name, nullptr);
        if (argc < 3 || std::strstr(name, argv[2])) platform = platforms[p];
    }
    if (!platform) return fail(argc > 2 ? argv[2] : "a platform", -1);
    cl_device_id device;
    if ((err = clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 1, &device, nullptr)))
        return fail("clGetDeviceIDs", err);
    cl_context context = clCreateContext(nullptr, 1, &device, nullptr, nullptr, &err);
    if (err) return fail("clCreateContext", err);
    cl_command_queue queue = clCreateCommandQueue(context, device, 0, &err);
    if (err) return fail("clCreateCommandQueue", err);
    cl_program program = clCreateProgramWithSource(context, 1, &kSource, nullptr, &err);
    if (err) return fail("clCreateProgramWithSource", err);
    if ((err = clBuildProgram(program, 1, &device, "-cl-std=CL1.2", nullptr, nullptr))) {
        std::vector<char> log(1 << 16);
        clGetProgramBuildInfo(program, device, CL_PROGRAM_BUILD_LOG, log.size() - 1, log.data(), nullptr);
        std::fprintf(stderr, "%s\n", log.data());
        return fail("clBuildProgram", err);
    }
    // Runs kernel `k` over n items on input x (in a buffer made with `flags`); returns out.
    auto run = [&](const char* k, cl_mem_flags flags, std::vector<float>& x, size_t n) {
        std::vector<int> out(8, -7);
        cl_kernel kernel = clCreateKernel(program, k, &err);
        cl_mem in =
            clCreateBuffer(context, CL_MEM_READ_ONLY | flags, x.size() * sizeof(float), x.data(), &err);
        cl_mem o = clCreateBuffer(context, CL_MEM_WRITE_ONLY, out.size() * sizeof(int), nullptr, &err);
        clSetKernelArg(kernel, 0, sizeof in, &in);
        clSetKernelArg(kernel, 1, sizeof o, &o);
        clEnqueueNDRangeKernel(queue, kernel, 1, nullptr, &n, nullptr, 0, nullptr, nullptr);
        clEnqueueReadBuffer(queue, o, CL_TRUE, 0, out.size() * sizeof(int), out.data(), 0, nullptr, nullptr);
        clReleaseMemObject(o);
        clReleaseMemObject(in);
        clReleaseKernel(kernel);
        return out;
    };
    bool right = true;
    if (mode == "negated-compare") {
        std::vector<float> x{1, 2, 1, 2, 1, 2, 1, 2};
        const std::vector<int> out = run("negated_compare", CL_MEM_COPY_HOST_PTR, x, 1);
        std::printf("%s: -(v > 1.5f) for v = 1 2 1 2 1 2 1 2:", name);
        for (int l = 0; l < 8; ++l) {
            std::printf(" %d", out[l]);
            right = right && out[l] == (l % 2 ? 1 : 0);
        }
        std::printf(" (OpenCL C: 0 1 0 1 0 1 0 1)\n");
    } else if (mode == "vector-literal") {
        std::vector<float> x{1.0f, 2.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
        for (const char* k : {"from_literal", "from_vstore4"}) {
            const std::vector<int> out = run(k, CL_MEM_COPY_HOST_PTR, x, 1);
            float f[4];
            std::memcpy(f, out.data(), sizeof f);
            std::printf("%s: %s %g %g %g %g (expected 2 3 2 3)\n", name, k, f[0], f[1], f[2], f[3]);
            right = right && f[0] == 2 && f[1] == 3 && f[2] == 2 && f[3] == 3;
        }
    } else if (mode == "vector-loop") {
        std::vector<float> x{1.0f, 2.0f, 3.0f, 4.0f, 0.0f, 0.0f, 0.0f, 0.0f};
        const std::vector<int> out = run("vector_loop", CL_MEM_COPY_HOST_PTR, x, 1);
        float f;
        std::memcpy(&f, out.data(), sizeof f);
        std::printf("%s: vector_loop %g (expected 48)\n", name, f);
        right = f == 48.0f;
    } else {
        std::vector<float> x{0.0f, 0.4f, 0.8f, 1.2f, 0.0f, 0.4f, 0.8f, 1.2f};
        const std::vector<int> use = run("from_use_host_ptr", CL_MEM_USE_HOST_PTR, x, 8);
        const std::vector<int> copy = run("from_copy_host_ptr", CL_MEM_COPY_HOST_PTR, x, 8);
        std::printf("%s: from_use_host_ptr", name);
        for (int l = 0; l < 8; ++l)
            std::printf(" %d", use[l]);
        std::printf(", from_copy_host_ptr");
        for (int l = 0; l < 8; ++l) {
            std::printf(" %d", copy[l]);
            const int want = x[l] > 0.5f ? 1 : 2;
            right = right && use[l] == want && copy[l] == want;
        }
        std::printf(" (expected 2 2 1 1 2 2 1 1 from both)\n");
    }
    clReleaseProgram(program);
    clReleaseCommandQueue(queue);
    clReleaseContext(context);
    return right ? 0 : 1;
}
