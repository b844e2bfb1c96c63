// Hostile input through the mssfem executable: parameter files, command-line values,
// surfaces (STL/OBJ/OFF/PLY) and voxel masks that are empty, garbage, truncated, not closed,
// non-finite, huge or out of range, inputs that mean nothing (an empty parameter file, an empty
// list item, several corrective rules where one is run, an option taken as --out's value) and
// counts computed from real inputs that overflow. Each must give a message naming the input
// (the needle), a non-zero exit and no result file. Complements tests/experiments/test_cli.cpp (13 other cases).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "mssfem/experiments/results/result_set.hpp"

namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

struct CliRun {
  int status;
  std::string err;
};

/// Runs the executable with args (prefix: shell commands run before it, e.g. a ulimit).
CliRun mssfem(const std::string& args, const std::string& dir, const std::string& prefix = "") {
  const std::string err_file = dir + "/stderr.txt";
  const std::string cmd = prefix + "exec " + std::string(MSSFEM_EXE) + " " + args + " --quiet 2> " +
                          err_file + " > /dev/null";
  const int rc = std::system(cmd.c_str());
  CliRun r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(err_file)};
  fs::remove(err_file);
  return r;
}

/// Result files under dir (the output folder's lock file is not one).
size_t files_in(const std::string& dir) {
  size_t n = 0;
  if (fs::exists(dir))
    for (const auto& e : fs::recursive_directory_iterator(dir)) n += e.is_regular_file() && e.path().filename() != ".mssfem.lock";
  return n;
}

struct Fixture {
  std::string dir;
  std::string file(const std::string& name, const std::string& bytes) const {
    const std::string p = dir + "/" + name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  // A parameter file of the default study with one subsection's entries replaced.
  std::string prm(const std::string& name, const std::string& body) const {
    return file(name, body);
  }
  std::string surface_prm(const std::string& name, const std::string& surface,
                          const std::string& sizes = "0.25") const {
    return file(name + ".prm",
                "subsection Study\n  set Brick sizes = " + sizes +
                    "\nend\nsubsection Geometry\n  set Type = surface\n  set Surface file = " +
                    surface + "\nend\n");
  }
  std::string mask_prm(const std::string& name, const std::string& mask_text) const {
    const std::string mask = file(name + ".mask", mask_text);
    return file(name + ".prm", "subsection Geometry\n  set Type = voxel-mask\n  set Mask file = " +
                                   mask + "\nend\n");
  }
};

std::string binary_stl(uint32_t announced, int present) {
  std::string b(80, '\0');
  b.replace(0, 6, "binary");
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<char>((announced >> (8 * i)) & 0xff));
  for (int t = 0; t < present; ++t) b.append(50, '\0');
  return b;
}

std::string garbage(size_t n, unsigned seed) {
  std::mt19937 g(seed);
  std::string s(n, '\0');
  for (auto& c : s) c = static_cast<char>(g() & 0xff);
  s[0] = 'X';  // not "solid"
  return s;
}

const char* const kTet = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";

// A simulate parameter file on a closed unit cube (cube.obj beside it) with the given end time
// and time step (implicit Euler, so any step is accepted by the stability check).
std::string sim_prm(const std::string& end_time, const std::string& dt) {
  return "subsection Geometry\n  set Surface file = cube.obj\n  set Brick size = 0.25\nend\n"
         "subsection Time\n  set Integrator = implicit_euler\n  set End time = " + end_time +
         "\n  set Time step = " + dt + "\nend\n";
}

TEST(Reliability, HostileInputIsRefusedWithoutResults) {
  const auto root = fs::temp_directory_path() / "mssfem_reliability_input";
  fs::remove_all(root);
  fs::create_directories(root);
  const Fixture fx{root.string()};
  const std::string out = fx.dir + "/out";
  const std::string o = " --out " + out;
  fs::create_directories(fx.dir + "/adir.stl");
  fs::create_directories(fx.dir + "/adir.prm");
  fx.file("cube.obj",
          "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
          "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\n"
          "f 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n");
  const std::string surf_ok =
      fx.file("ok.obj", std::string(kTet) + "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  struct Case {
    std::string what, args, needle;
  };
  const std::vector<Case> cases = {
      // --- surfaces, through `mssfem run` with Geometry/Type = surface ---
      {"empty STL", "run " + fx.surface_prm("s1", fx.file("empty.stl", "")),
       "empty.stl': empty file"},
      {"binary garbage STL", "run " + fx.surface_prm("s2", fx.file("garbage.stl", garbage(300, 1))),
       "garbage.stl'"},
      {"truncated binary STL",
       "run " + fx.surface_prm("s3", fx.file("trunc.stl", binary_stl(10, 2))),
       "trunc.stl': truncated binary STL (header announces 10 triangles"},
      {"huge binary STL count",
       "run " + fx.surface_prm("s4", fx.file("huge.stl", binary_stl(0xffffffffu, 1))),
       "huge.stl': truncated binary STL (header announces 4294967295"},
      {"binary STL longer than its header announces",
       "run " + fx.surface_prm("s28", fx.file("long.stl", binary_stl(1, 3))),
       "long.stl': binary STL longer than its header announces (1 triangles"},
      {"STL shorter than its header", "run " + fx.surface_prm("s5", fx.file("tiny.stl", "abc")),
       "tiny.stl': truncated binary STL"},
      {"ASCII STL without facets",
       "run " + fx.surface_prm("s6", fx.file("nofacet.stl", "solid x\nendsolid x\n")),
       "nofacet.stl'"},
      {"NaN coordinates (STL)",
       "run " +
           fx.surface_prm(
               "s7",
               fx.file("nan.stl",
                       "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex nan 0 0\n"
                       "vertex 0 1 0\nendloop\nendfacet\nendsolid x\n")),
       "nan.stl'"},
      {"Inf coordinates (OBJ)",
       "run " + fx.surface_prm("s8", fx.file("inf.obj", "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n")),
       "inf.obj'"},
      {"not closed (one triangle)",
       "run " + fx.surface_prm("s9", fx.file("open.obj", std::string(kTet) + "f 1 2 3\n")),
       "open.obj' at brick size 0.25"},
      {"face index out of range (OBJ)",
       "run " + fx.surface_prm("s10", fx.file("index.obj", std::string(kTet) + "f 1 2 9\n")),
       "index.obj'"},
      {"huge OFF counts",
       "run " + fx.surface_prm("s11", fx.file("huge.off", "OFF\n2000000000 2000000000 0\n0 0 0\n")),
       "huge.off': header announces 2000000000 vertices"},
      {"OFF with fewer vertices than announced",
       "run " + fx.surface_prm("s12", fx.file("short.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n3 0 1 2\n")),
       "short.off'"},
      {"negative OFF face index",
       "run " +
           fx.surface_prm("s21", fx.file("neg.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n")),
       "neg.off': face 0 refers to vertex -1"},
      {"OFF face announcing 3.3e12 vertices (fuzzer find)",
       "run " + fx.surface_prm("s22", fx.file("bigface.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n"
                                                              "3.3e12 0 1 2\n")),
       "bigface.off': face 0 announces 3300000000000"},
      {"COFF vertex colour count changes (fuzzer find)",
       "run " + fx.surface_prm("s23", fx.file("ragged.off", "COFF\n3 1 0\n0 0 0 255 0 0\n1 0 0\n"
                                                             "0 1 0\n3 0 1 2\n")),
       "ragged.off': vertex 1 has 3 numbers, vertex 0 has 6"},
      {"binary OFF",
       "run " + fx.surface_prm("s24", fx.file("bin.off", std::string("OFF BINARY\n\0\0\0\3", 15))),
       "bin.off': binary OFF is not supported"},
      {"PLY list count beyond the file (fuzzer find)",
       "run " + fx.surface_prm(
                    "s25",
                    fx.file("list.ply",
                            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                            "property float y\nproperty float z\nelement face 1\n"
                            "property list int int vertex_indices\nend_header\n0 0 0\n1 0 0\n"
                            "0 1 0\n1200000000 0 1 2\n")),
       "list.ply': PLY face 0 list 'vertex_indices' announces"},
      {"PLY integer coordinates (null dereference in CGAL without assertions)",
       "run " + fx.surface_prm(
                    "s26",
                    fx.file("intxyz.ply",
                            "ply\nformat ascii 1.0\nelement vertex 3\nproperty int x\n"
                            "property int y\nproperty int z\nelement face 1\n"
                            "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n"
                            "0 1 0\n3 0 1 2\n")),
       "intxyz.ply': PLY vertex property 'x' must be float or double"},
      {"PLY body shorter than its header (fuzzer find)",
       "run " + fx.surface_prm(
                    "s27",
                    fx.file("shortbody.ply",
                            "ply\nformat ascii 1.0\nelement face 7\n"
                            "property list int int vertex_indices\nelement face2 7\n"
                            "property list int int vertex_indices\nend_header\n0 0 x\n")),
       "shortbody.ply': PLY face 2 of 7: property 'vertex_indices' is missing or malformed"},
      {"OFF garbage", "run " + fx.surface_prm("s13", fx.file("garbage.off", garbage(200, 2))),
       "garbage.off'"},
      {"PLY garbage", "run " + fx.surface_prm("s14", fx.file("garbage.ply", garbage(200, 3))),
       "garbage.ply'"},
      {"PLY huge element count",
       "run " + fx.surface_prm(
                    "s15",
                    fx.file("huge.ply",
                            "ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\n"
                            "property float y\nproperty float z\nend_header\n0 0 0\n")),
       "huge.ply': PLY header line 3: header announces 99999999999"},
      {"PLY property before element",
       "run " +
           fx.surface_prm("s16",
                          fx.file("prop.ply",
                                  "ply\nformat ascii 1.0\nproperty float x\nelement face 1\n"
                                  "property list uchar int vertex_indices\nend_header\n3 0 1 2\n")),
       "prop.ply': PLY header line 3: property before any element"},
      {"unsupported extension", "run " + fx.surface_prm("s17", fx.file("shape.xyz", "0 0 0\n")),
       "unsupported extension '.xyz'"},
      {"surface is a directory", "run " + fx.surface_prm("s18", fx.dir + "/adir.stl"),
       "adir.stl': no such file"},
      {"negative brick size", "run " + fx.surface_prm("s19", surf_ok, "-0.1"),
       "'Study/Brick sizes': '-0.1'"},
      {"brick size with trailing junk", "run " + fx.surface_prm("s20", surf_ok, "0.1abc"),
       "'Study/Brick sizes': '0.1abc'"},
      // --- voxel masks, through `mssfem run` with Geometry/Type = voxel-mask ---
      {"mask with too few cells", "run " + fx.mask_prm("m1", "2 2 1 1 1 1\n11\n1\n"),
       "m1.mask': voxel mask has 3 cells, header announces 4"},
      {"mask with too many cells", "run " + fx.mask_prm("m2", "2 1 1 1 1 1\n111\n"),
       "m2.mask': voxel mask has more cells"},
      {"mask with a bad character", "run " + fx.mask_prm("m3", "2 1 1 1 1 1\n1x\n"),
       "m3.mask': unexpected character 'x'"},
      {"mask with a huge count", "run " + fx.mask_prm("m4", "100000 1 1 1 1 1\n1\n"),
       "m4.mask': voxel count 100000 along x"},
      {"mask over the voxel limit", "run " + fx.mask_prm("m5", "4096 4096 8 1 1 1\n1\n"),
       "m5.mask': 134217728 voxels"},
      {"mask with a negative brick size", "run " + fx.mask_prm("m6", "1 1 1 -1 1 1\n1\n"),
       "m6.mask': brick size -1 along x"},
      {"mask with NaN brick size", "run " + fx.mask_prm("m7", "1 1 1 1 nan 1\n1\n"), "m7.mask'"},
      {"mask without a brick", "run " + fx.mask_prm("m8", "2 1 1 1 1 1\n00\n"),
       "m8.mask': voxel mask is empty"},
      {"mask without a header", "run " + fx.mask_prm("m9", "11\n"), "m9.mask': voxel mask header"},
      {"empty mask file", "run " + fx.mask_prm("m10", ""), "m10.mask': voxel mask header"},
      {"missing mask file",
       "run " +
           fx.file("m11.prm", "subsection Geometry\n  set Type = voxel-mask\n  set Mask file = " +
                                  fx.dir + "/nope.mask\nend\n"),
       "nope.mask': cannot open"},
      // --- parameter files ---
      {"negative Young's modulus",
       "run " + fx.prm("p1.prm", "subsection Material\n  set Young's modulus = -1\nend\n"),
       "Young's modulus"},
      {"non-numeric Young's modulus",
       "run " + fx.prm("p2.prm", "subsection Material\n  set Young's modulus = abc\nend\n"),
       "Young's modulus"},
      {"negative density",
       "run " + fx.prm("p3.prm", "subsection Material\n  set Density = -1\nend\n"), "Density"},
      {"tolerance out of range",
       "run " + fx.prm("p4.prm", "subsection Reference\n  set Tolerance = 0.9\nend\n"),
       "Tolerance"},
      {"Max DOFs out of range",
       "run " + fx.prm("p5.prm", "subsection Reference\n  set Max DOFs = 10\nend\n"), "Max DOFs"},
      {"unknown geometry type",
       "run " + fx.prm("p6.prm", "subsection Geometry\n  set Type = sphere\nend\n"), "sphere"},
      {"NaN in a vector",
       "run " + fx.prm("p7.prm", "subsection Geometry\n  set Lower corner = 0, 0, nan\nend\n"),
       "'Geometry/Lower corner'"},
      {"words in a vector",
       "run " + fx.prm("p8.prm", "subsection Loads\n  set Gravity = a, b, c\nend\n"),
       "'Loads/Gravity'"},
      {"two-component vector",
       "run " + fx.prm("p9.prm", "subsection Loads\n  set Gravity = 0, 0\nend\n"),
       "'Loads/Gravity'"},
      {"unknown model",
       "run " + fx.prm("p10.prm", "subsection Study\n  set Models = baudet, abaqus\nend\n"),
       "'abaqus'"},
      {"unknown corrective rule",
       "run " + fx.prm("p11.prm", "subsection Study\n  set Corrective rule = foo\nend\n"),
       "Corrective rule"},
      {"unknown subsection",
       "run " + fx.prm("p12.prm", "subsection Solver\n  set Tolerance = 1\nend\n"), "Solver"},
      {"name with a slash",
       "run " + fx.prm("p13.prm", "subsection Study\n  set Name = ../x\nend\n"), "'Study/Name'"},
      {"bad boolean",
       "run " + fx.prm("p14.prm", "subsection Study\n  set Large load variant = maybe\nend\n"),
       "Large load variant"},
      {"traction without a set name",
       "run " +
           fx.prm("p15.prm", "subsection Loads\n  set Traction resultant = top 1, 2, 3\nend\n"),
       "'Loads/Traction resultant'"},
      {"set on an unknown axis",
       "run " + fx.prm("p16.prm", "subsection Boundary\n  set Sets = base: w=0; top: z=0.3\nend\n"),
       "w=0'"},
      {"upper corner below lower",
       "run " + fx.prm("p17.prm", "subsection Geometry\n  set Upper corner = -1, 1, 1\nend\n"),
       "'Geometry/Upper corner' = '-1, 1, 1'"},
      {"malformed prescribed displacement",
       "run " + fx.prm("p18.prm",
                       "subsection Boundary\n  set Prescribed displacement = top: 1, 2\nend\n"),
       "'Boundary/Prescribed displacement'"},
      {"binary garbage parameter file", "run " + fx.prm("p19.prm", garbage(400, 4)), "p19.prm'"},
      {"unterminated subsection",
       "run " + fx.prm("p20.prm", "subsection Material\n  set Density = 1\n"), "p20.prm'"},
      {"empty parameter file name", "run ''", "parameter file"},
      // --- command-line values ---
      {"--E inf", "shear-beam --E inf" + o, "--E inf"},
      {"--E not a number", "shear-beam --E abc" + o, "--E"},
      {"--nu NaN", "shear-beam --nu nan" + o, "--nu nan"},
      {"negative resolution", "shear-beam --resolutions 2x2x-1" + o, "resolution '2x2x-1'"},
      {"resolution overflowing int", "shear-beam --resolutions 99999999999x1x1" + o,
       "resolution '99999999999x1x1'"},
      {"resolution over the brick limit", "shear-beam --resolutions 2226868" + o,
       "resolution '2226868': more than 67108864 bricks"},
      {"four-axis resolution", "tensile --resolutions 2x2x6x7" + o, "resolution '2x2x6x7'"},
      {"unknown --model", "tensile --model abaqus" + o, "abaqus"},
      {"--reference-tolerance out of range", "shear-beam --reference-tolerance 2" + o,
       "--reference-tolerance"},
      {"unknown --corrective", "tensile --corrective sometimes" + o, "sometimes"},
      // --- inputs that mean nothing: refused, never a default run ---
      {"parameter file that is a directory", "run " + fx.dir + "/adir.prm", "adir.prm': not a regular file"},
      {"empty parameter file", "run " + fx.prm("e1.prm", ""), "e1.prm': sets no parameter"},
      {"parameter file of comments only", "run " + fx.prm("e2.prm", "# nothing\n   \n# set x = 1\n"),
       "e2.prm': sets no parameter"},
      {"parameter file of empty subsections",
       "run " + fx.prm("e3.prm", "subsection Study\nend\nsubsection Material\nend\n"),
       "e3.prm': sets no parameter"},
      {"empty simulate parameter file", "simulate " + fx.prm("e4.prm", "\n"), "e4.prm': sets no parameter"},
      {"model list with a trailing comma",
       "run " + fx.prm("e5.prm", "subsection Study\n  set Models = baudet,\nend\n"),
       "'Study/Models' = 'baudet,': an empty item"},
      {"model list of commas",
       "run " + fx.prm("e6.prm", "subsection Study\n  set Models = , ,\nend\n"),
       "'Study/Models' = ', ,': an empty item"},
      {"two corrective rules in a structural study", "shear-beam --corrective trace,none" + o,
       "--corrective trace,none: `mssfem shear-beam` runs one corrective rule"},
      {"two corrective rules in the cantilever", "cantilever --corrective deformation,applied" + o,
       "`mssfem cantilever` runs one corrective rule"},
      {"two corrective rules in the modal study", "modal --corrective none,trace" + o,
       "`mssfem modal` runs one corrective rule"},
      {"two corrective rules in reproduce", "reproduce --corrective trace,none" + o,
       "`mssfem reproduce` runs one corrective rule"},
      {"--out swallowing the next option", "table1 --out --quiet", "--out '--quiet': looks like an option"},
      {"--out swallowing --no-node-files", "shear-beam --out --no-node-files", "--out '--no-node-files'"},
      {"empty --out", "tensile --out ''", "--out '': must name a folder"},
      {"simulate --out swallowing the next option", "simulate " + fx.prm("e7.prm", "set x = 1\n") + " --out --no-render",
       "--out '--no-render'"},
      {"unknown bench section", "bench --only explicit,nosuch" + o, "nosuch not in"},
      {"parameter file including itself",
       "run " + fx.file("i1.prm", "include " + fx.dir + "/i1.prm\n"), "include cycle: "},
      {"parameter files including each other",
       "run " + fx.file("i2.prm", "set x = 1\ninclude " + fx.dir + "/i3.prm\n") +
           (fx.file("i3.prm", "include " + fx.dir + "/i2.prm\n"), ""),
       "i3.prm -> " + fx.dir + "/i2.prm"},
      {"include of a missing file", "run " + fx.file("i4.prm", "include " + fx.dir + "/none.prm\n"),
       "includes '" + fx.dir + "/none.prm': no such file"},
      {"include is followed (its bad model is reported)",
       "run " + fx.file("i5.prm", "include " + fx.dir + "/i6.prm\n") +
           (fx.file("i6.prm", "subsection Study\n  set Models = nosuch\nend\n"), ""),
       "'nosuch'"},
      {"study name '..'", "run " + fx.prm("n1.prm", "subsection Study\n  set Name = ..\nend\n"),
       "'Study/Name' = '..': must be a file name"},
      {"hidden study name", "run " + fx.prm("n2.prm", "subsection Study\n  set Name = .x\nend\n"),
       "'Study/Name' = '.x'"},
      {"study name of 200 characters",
       "run " + fx.prm("n3.prm", "subsection Study\n  set Name = " + std::string(200, 'a') + "\nend\n"),
       "(200 characters)': must be a file name"},
      {"simulation name escaping --out",
       "simulate " + fx.file("n4.prm", sim_prm("1", "0.01") +
                                           "subsection Simulation\n  set Name = ../escape\nend\n"),
       "'Simulation/Name' = '../escape'"},
      {"simulation name with a space",
       "simulate " + fx.file("n5.prm", sim_prm("1", "0.01") +
                                           "subsection Simulation\n  set Name = a b\nend\n"),
       "'Simulation/Name' = 'a b'"},
      // --- load scales below what positions in double precision resolve ---
      {"stiffness 1e16 on the shear beam", "shear-beam --E 1e16" + o,
       "loads: strain scale 2.22222e-21 (max of |F| / (E L^2) with |F| = 2e-06 N, E = 1e+16 Pa"},
      {"stiffness 1e250 in a parameter file",
       "run " + fx.prm("k1.prm", "subsection Material\n  set Young's modulus = 1e250\nend\n"),
       "is below 1e-13: positions x = X + u do not resolve"},
      {"gravity on a cantilever of E = 1e30", "cantilever --E 1e30" + o, "loads: strain scale"},
      {"a prescribed displacement of 1e-20 m",
       "run " + fx.prm("k2.prm", "subsection Loads\n  set Traction resultant = \nend\n"
                                 "subsection Boundary\n  set Prescribed displacement = top: 1e-20, 0, 0\nend\n"),
       "max |u_D| = 1e-20 m) is below 1e-13"},
      // --- counts computed from real inputs: range-checked before the integer cast ---
      {"simulate steps overflowing int", "simulate " + fx.file("t1.prm", sim_prm("1e12", "0.01")),
       "steps = End time 1e+12 s / Time step 0.01 s = 1e+14: must give a finite count"},
      {"simulate denormal time step", "simulate " + fx.file("t2.prm", sim_prm("1", "1e-310")),
       "'Time/Time step' = '1e-310': not a normal double"},
      {"simulate steps from a tiny time step", "simulate " + fx.file("t3.prm", sim_prm("1e3", "1e-300")),
       "steps = End time 1000 s / Time step 1e-300 s = 1e+303: must give a finite count"},
      {"denormal Young's modulus",
       "run " + fx.prm("d1.prm", "subsection Material\n  set Young's modulus = 4e-320\nend\n"),
       "'Material/Young's modulus' = '4e-320': not a normal double"},
      {"denormal density (simulate)",
       "simulate " + fx.file("d2.prm", sim_prm("1", "0.01") +
                                           "subsection Material\n  set Density = 1e-315\nend\n"),
       "'Material/Density' = '1e-315': not a normal double"},
      // --- refused before any work: every model on every resolution, and the output folder ---
      {"Baudet on a 1x1x1 cantilever (eq. (10) aspect limit)",
       "cantilever --resolutions 1x1x1,2x1x1 --model baudet --no-large-load",
       "cantilever 1x1x1, model baudet: baudet_springs: brick 0 (sizes 0.4 x 0.1 x 0.1 m"},
      {"Baudet below its nu limit on cubes", "shear-beam --nu -0.4 --model baudet --resolutions 2x2x6",
       "shear-beam 2x2x6, model baudet: baudet_springs: brick 0"},
      {"Baudet below its nu limit in a parameter file",
       "run " + fx.prm("nu1.prm", "subsection Study\n  set Models = fem-q1, baudet\nend\n"
                                  "subsection Material\n  set Poisson's ratio = -0.3\nend\n"),
       ", model baudet: baudet_springs: brick 0"},
      {"Baudet at nu = -0.5 on the cantilever", "cantilever --nu -0.5 --model baudet --no-large-load",
       "cantilever 4x1x1, model baudet: baudet_springs: brick 0"},
      {"Baudet at nu = -0.45 on the L-shape's cubes",
       "l-shape --nu -0.45 --model fem-q1,baudet --resolutions 2x2x2 --no-large-load",
       "l-shape 2x2x2, model baudet: baudet_springs: brick 0"},
      {"an output folder under a file", "table1 --out " + fx.file("plain", "x") + "/sub",
       "the output folder cannot be created"},
  };
  ASSERT_GE(cases.size(), 25u);
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    fs::remove_all(out);
    const std::string args = c.args.find(" --out ") == std::string::npos ? c.args + o : c.args;
    const CliRun r = mssfem(args, fx.dir);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_NE(r.err.find(c.needle), std::string::npos)
        << args << "\nexpected: " << c.needle << "\nstderr: " << r.err;
    EXPECT_EQ(r.err.find("Assertion"), std::string::npos) << r.err;  // no crash
    EXPECT_EQ(r.err.find("Sanitizer"), std::string::npos) << r.err;
    EXPECT_LT(r.err.size(), 2000u) << "message too long (stack dump?): " << r.err;
    EXPECT_EQ(files_in(out), 0u) << args << ": left a result behind";
    for (const char* stray : {"--quiet", "--no-node-files", "--no-render"})
      EXPECT_FALSE(fs::exists(stray)) << args << ": wrote into a folder named " << stray;
  }
  fs::remove_all(out);
}

TEST(Reliability, AStudyThatCannotWriteItsFilesKeepsThePreviousSet) {
  // A full disk, for real: the second run writes under a 16-block file-size limit (write(2)
  // fails with EFBIG, SIGXFSZ ignored), which its 14 kB per-node CSV exceeds. It must fail with
  // the file named, publish nothing, and leave the first run's set whole.
  const std::string dir = fs::temp_directory_path().string() + "/mssfem_hostile_full_" +
                          std::to_string(::getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string out = dir + "/out";
  const std::string study = "cantilever --quick --model baudet --no-large-load --out " + out;
  ASSERT_EQ(mssfem(study, dir).status, 0);
  std::string why;
  ASSERT_TRUE(mssfem::experiments::result_set_intact(out + "/cantilever.json", &why)) << why;
  // PMIx's shared-memory store (MPI start-up) would hit the limit first: its hash store instead.
  const CliRun r =
      mssfem(study + " --E 2000", dir, "trap '' XFSZ; ulimit -f 16; PMIX_MCA_gds=hash ");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("cantilever_baudet_8x2x2.csv"), std::string::npos) << r.err;
  EXPECT_TRUE(mssfem::experiments::result_set_intact(out + "/cantilever.json", &why)) << why;
  std::ifstream f(out + "/cantilever.json");
  const std::string json((std::istreambuf_iterator<char>(f)), {});
  EXPECT_EQ(json.find("\"E\": 2000"), std::string::npos) << "the failed run's record was published";
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().rfind(".staging-", 0), std::string::npos) << e.path();
  fs::remove_all(dir);
}

TEST(Reliability, AFolderAnotherRunHoldsIsRefusedAndKept) {
  // The lock of a running command (held here) refuses a second run on the same folder before
  // any work, and the refused run changes nothing in it.
  const std::string dir = fs::temp_directory_path().string() + "/mssfem_hostile_lock_" +
                          std::to_string(::getpid());
  fs::remove_all(dir);
  const mssfem::experiments::OutputLock held(dir);
  std::ofstream(dir + "/table1.csv") << "old\n";
  const CliRun r = mssfem("table1 --out " + dir, dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("the output folder is in use by another mssfem run (pid " +
                       std::to_string(::getpid()) + ")"),
            std::string::npos)
      << r.err;
  std::ifstream f(dir + "/table1.csv");
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, "old");
  EXPECT_EQ(files_in(dir), 1u);
  fs::remove_all(dir);
}

}  // namespace
