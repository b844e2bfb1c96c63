// Off-screen VTK rendering of the skin: PNG frames and a contact sheet. Where there is
// no DISPLAY an Xvfb server is started for the duration of the rendering (-displayfd picks a
// free display number) and stopped afterwards.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vtkActor.h>
#include <vtkAutoInit.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkErrorCode.h>
#include <vtkImageData.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "mssfem/experiments/drivers/simulate.hpp"
#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/error.hpp"

VTK_MODULE_INIT(vtkRenderingOpenGL2);
VTK_MODULE_INIT(vtkInteractionStyle);
VTK_MODULE_INIT(vtkRenderingFreeType);

extern char** environ;

namespace mssfem::experiments {
namespace {

/// The full path of an executable found on PATH, or empty.
std::string find_on_path(const std::string& exe) {
  const char* p = std::getenv("PATH");
  std::stringstream ss(p ? p : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':'))
    if (!dir.empty() && ::access((dir + "/" + exe).c_str(), X_OK) == 0) return dir + "/" + exe;
  return "";
}
bool on_path(const std::string& exe) { return !find_on_path(exe).empty(); }

/// An Xvfb server for this process when DISPLAY is unset; restores the environment after.
class VirtualDisplay {
 public:
  VirtualDisplay() {
    const char* d = std::getenv("DISPLAY");
    if (d && *d) return;
    // The server is this process's helper: it gets SIGTERM when this process dies, however it
    // dies (PR_SET_PDEATHSIG), and inherits no descriptor but /dev/null and the pipe on which it
    // reports its display (an inherited descriptor would keep, e.g., MPI's orted waiting on its
    // parent's pipe after the parent is killed).
    const std::string exe = find_on_path("Xvfb");
    if (exe.empty()) throw std::runtime_error("render: Xvfb is not on PATH");
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("render: pipe() failed");
    std::vector<std::string> args = {exe,  "-displayfd", "3", "-screen", "0", "1920x1080x24",
                                     "-nolisten", "tcp", "-noreset"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ == 0) {  // async-signal-safe calls only until execve
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(127);  // the parent died before the line above
      const int null = ::open("/dev/null", O_RDWR);
      if (null < 0 || ::dup2(null, 0) < 0 || ::dup2(null, 1) < 0 || ::dup2(null, 2) < 0 ||
          ::dup2(fds[1], 3) < 0 || ::fcntl(3, F_SETFD, 0) < 0)  // (dup2 onto itself keeps CLOEXEC)
        ::_exit(127);
      ::close_range(4, ~0U, 0);
      ::execve(exe.c_str(), argv.data(), environ);
      ::_exit(127);
    }
    const int spawn_errno = errno;
    ::close(fds[1]);
    if (pid_ < 0) {
      ::close(fds[0]);
      pid_ = -1;
      throw std::runtime_error(std::string("render: cannot start Xvfb: ") +
                               std::strerror(spawn_errno));
    }
    std::string num;
    char c;
    while (::read(fds[0], &c, 1) == 1 && c != '\n') num += c;
    ::close(fds[0]);
    if (num.empty()) {
      stop();
      throw std::runtime_error("render: Xvfb did not report a display number");
    }
    ::setenv("DISPLAY", (":" + num).c_str(), 1);
    started_ = true;
  }
  ~VirtualDisplay() { stop(); }
  VirtualDisplay(const VirtualDisplay&) = delete;
  VirtualDisplay& operator=(const VirtualDisplay&) = delete;

 private:
  void stop() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int st = 0;
      ::waitpid(pid_, &st, 0);
      pid_ = -1;
    }
    if (started_) ::unsetenv("DISPLAY");
    started_ = false;
  }
  pid_t pid_ = -1;
  bool started_ = false;
};

vtkNew<vtkPolyData> make_poly(const mesh::TriangleSurface& s, const Eigen::MatrixX3d& x,
                              const Eigen::VectorXd& scalar) {
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(x.rows());
  for (Eigen::Index i = 0; i < x.rows(); ++i) pts->SetPoint(i, x(i, 0), x(i, 1), x(i, 2));
  vtkNew<vtkCellArray> tris;
  for (Eigen::Index t = 0; t < s.triangles.rows(); ++t) {
    const vtkIdType ids[3] = {s.triangles(t, 0), s.triangles(t, 1), s.triangles(t, 2)};
    tris->InsertNextCell(3, ids);
  }
  vtkNew<vtkDoubleArray> a;
  a->SetName("u");
  a->SetNumberOfTuples(scalar.size());
  for (Eigen::Index i = 0; i < scalar.size(); ++i) a->SetValue(i, scalar(i));
  vtkNew<vtkPolyData> p;
  p->SetPoints(pts);
  p->SetPolys(tris);
  p->GetPointData()->SetScalars(a);
  return p;
}

vtkNew<vtkPolyData> make_points(const Eigen::MatrixX3d& x) {
  vtkNew<vtkPoints> pts;
  vtkNew<vtkCellArray> verts;
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const vtkIdType id = pts->InsertNextPoint(x(i, 0), x(i, 1), x(i, 2));
    verts->InsertNextCell(1, &id);
  }
  vtkNew<vtkPolyData> p;
  p->SetPoints(pts);
  p->SetVerts(verts);
  return p;
}

/// RGB pixels of the window (row 0 at the bottom, VTK convention).
struct Image {
  int w = 0, h = 0;
  std::vector<unsigned char> rgb;
};

void write_png(const std::string& path, const Image& im) {
  vtkNew<vtkImageData> data;
  data->SetDimensions(im.w, im.h, 1);
  data->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  std::memcpy(data->GetScalarPointer(), im.rgb.data(), im.rgb.size());
  mssfem::write_atomically_to_path(path, [&](const std::string& tmp) {
    vtkNew<vtkPNGWriter> w;
    w->SetFileName(tmp.c_str());
    w->SetInputData(data);
    w->Write();
    if (w->GetErrorCode() != vtkErrorCode::NoError || !std::filesystem::exists(tmp) ||
        std::filesystem::file_size(tmp) == 0)
      throw std::runtime_error("VTK failed to write '" + path + "': " +
                               vtkErrorCode::GetStringFromErrorCode(w->GetErrorCode()));
  });
}

}  // namespace

bool rendering_available(std::string* why) {
  const char* d = std::getenv("DISPLAY");
  if (d && *d) return true;
  if (on_path("Xvfb")) return true;
  if (why) *why = "no DISPLAY and no Xvfb on the PATH";
  return false;
}

void render_frames(const RenderScene& scene, const std::vector<std::string>& png_paths,
                   const std::string& sheet_path, const std::vector<int>& sheet, int columns) {
  const size_t nf = scene.positions.size();
  if (!scene.surface || png_paths.size() != nf || scene.scalar.size() != nf || scene.times.size() != nf)
    throw std::invalid_argument("render_frames: frames, scalars, times and paths differ in number");
  if (nf == 0) return;
  VirtualDisplay display;
  // Bounds over all frames, so the camera is fixed for the whole motion.
  Eigen::Vector3d lo = scene.positions[0].colwise().minCoeff().transpose(), hi = scene.positions[0].colwise().maxCoeff().transpose();
  for (const auto& p : scene.positions) {
    lo = lo.cwiseMin(p.colwise().minCoeff().transpose());
    hi = hi.cwiseMax(p.colwise().maxCoeff().transpose());
  }
  vtkNew<vtkRenderWindow> win;
  win->SetOffScreenRendering(1);
  win->SetSize(scene.width, scene.height);
  win->SetMultiSamples(0);
  vtkNew<vtkRenderer> ren;
  ren->SetBackground(1.0, 1.0, 1.0);
  win->AddRenderer(ren);
  vtkNew<vtkLookupTable> lut;
  lut->SetHueRange(0.667, 0.0);
  lut->SetTableRange(0.0, scene.scalar_max);
  lut->Build();
  vtkNew<vtkPolyDataNormals> normals;
  normals->SetFeatureAngle(60.0);
  normals->SplittingOff();
  normals->ConsistencyOn();
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputConnection(normals->GetOutputPort());
  mapper->SetLookupTable(lut);
  mapper->SetScalarRange(0.0, scene.scalar_max);
  mapper->ScalarVisibilityOn();
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  actor->GetProperty()->SetInterpolationToPhong();
  actor->GetProperty()->SetSpecular(0.2);
  ren->AddActor(actor);
  vtkNew<vtkPolyDataMapper> mk_mapper[2];
  vtkNew<vtkActor> mk_actor[2];
  const double mk_color[2][3] = {{0.1, 0.1, 0.1}, {0.85, 0.0, 0.6}};
  for (int k = 0; k < 2; ++k) {
    mk_actor[k]->SetMapper(mk_mapper[k]);
    mk_actor[k]->GetProperty()->SetColor(mk_color[k][0], mk_color[k][1], mk_color[k][2]);
    mk_actor[k]->GetProperty()->SetPointSize(3.0f);
    mk_actor[k]->GetProperty()->SetRepresentationToPoints();
    mk_actor[k]->GetProperty()->LightingOff();
    ren->AddActor(mk_actor[k]);
  }
  vtkNew<vtkScalarBarActor> bar;
  bar->SetLookupTable(lut);
  bar->SetTitle(scene.scalar_name.c_str());
  bar->SetNumberOfLabels(3);
  bar->SetWidth(0.08);
  bar->SetHeight(0.5);
  bar->SetPosition(0.9, 0.25);
  bar->GetTitleTextProperty()->SetColor(0, 0, 0);
  bar->GetLabelTextProperty()->SetColor(0, 0, 0);
  bar->GetTitleTextProperty()->SetFontSize(12);
  bar->GetLabelTextProperty()->SetFontSize(11);
  bar->UnconstrainedFontSizeOn();
  ren->AddViewProp(bar);
  vtkNew<vtkTextActor> text;
  text->GetTextProperty()->SetColor(0, 0, 0);
  text->GetTextProperty()->SetFontSize(std::max(12, scene.height / 20));
  text->SetDisplayPosition(10, 10);
  ren->AddViewProp(text);
  // Camera: looking at the centre along -camera_direction, bounds fitted.
  const Eigen::Vector3d c = 0.5 * (lo + hi);
  const Eigen::Vector3d dir = scene.camera_direction.normalized();
  vtkCamera* cam = ren->GetActiveCamera();
  cam->SetFocalPoint(c.x(), c.y(), c.z());
  const double R = 0.5 * (hi - lo).norm();
  cam->SetPosition(c.x() + 4 * R * dir.x(), c.y() + 4 * R * dir.y(), c.z() + 4 * R * dir.z());
  cam->SetViewUp(scene.view_up.x(), scene.view_up.y(), scene.view_up.z());
  const double b[6] = {lo.x(), hi.x(), lo.y(), hi.y(), lo.z(), hi.z()};
  ren->ResetCamera(b);
  cam->Zoom(1.15);
  ren->ResetCameraClippingRange(b);

  std::vector<Image> images(nf);
  for (size_t f = 0; f < nf; ++f) {
    auto poly = make_poly(*scene.surface, scene.positions[f], scene.scalar[f]);
    normals->SetInputData(poly);
    for (int k = 0; k < 2; ++k) {
      if (f < scene.marker_points[k].size()) {
        auto pts = make_points(scene.marker_points[k][f]);
        mk_mapper[k]->SetInputData(pts);
        mk_actor[k]->SetVisibility(1);
      } else {
        mk_actor[k]->SetVisibility(0);
      }
    }
    std::ostringstream label;
    label.precision(3);
    label << scene.title << "  t = " << std::fixed << scene.times[f] << " s";
    text->SetInput(label.str().c_str());
    win->Render();
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(win);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->Update();
    vtkImageData* img = grab->GetOutput();
    int dims[3];
    img->GetDimensions(dims);
    Image& im = images[f];
    im.w = dims[0];
    im.h = dims[1];
    im.rgb.resize(static_cast<size_t>(im.w) * static_cast<size_t>(im.h) * 3);
    std::memcpy(im.rgb.data(), img->GetScalarPointer(), im.rgb.size());
    write_png(png_paths[f], im);
  }
  if (sheet.empty() || sheet_path.empty()) return;
  // Contact sheet: tiles at half size (2x2 box filter), `columns` per row, first frame top left.
  const int tw = images[0].w / 2, th = images[0].h / 2;
  const int n = static_cast<int>(sheet.size());
  const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  Image S;
  S.w = cols * tw;
  S.h = rows * th;
  S.rgb.assign(static_cast<size_t>(S.w) * static_cast<size_t>(S.h) * 3, 255);
  for (int k = 0; k < n; ++k) {
    const Image& im = images.at(static_cast<size_t>(sheet[static_cast<size_t>(k)]));
    const int r = k / cols, col = k % cols;
    const int y0 = (rows - 1 - r) * th, x0 = col * tw;  // row 0 at the bottom in VTK images
    for (int y = 0; y < th; ++y)
      for (int x = 0; x < tw; ++x)
        for (int ch = 0; ch < 3; ++ch) {
          int sum = 0;
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx)
              sum += im.rgb[(static_cast<size_t>(2 * y + dy) * static_cast<size_t>(im.w) + static_cast<size_t>(2 * x + dx)) * 3 + static_cast<size_t>(ch)];
          S.rgb[(static_cast<size_t>(y0 + y) * static_cast<size_t>(S.w) + static_cast<size_t>(x0 + x)) * 3 + static_cast<size_t>(ch)] =
              static_cast<unsigned char>((sum + 2) / 4);
        }
    // a thin grey frame between tiles
    for (int x = 0; x < tw; ++x)
      for (int ch = 0; ch < 3; ++ch)
        S.rgb[(static_cast<size_t>(y0) * static_cast<size_t>(S.w) + static_cast<size_t>(x0 + x)) * 3 + static_cast<size_t>(ch)] = 200;
    for (int y = 0; y < th; ++y)
      for (int ch = 0; ch < 3; ++ch)
        S.rgb[(static_cast<size_t>(y0 + y) * static_cast<size_t>(S.w) + static_cast<size_t>(x0)) * 3 + static_cast<size_t>(ch)] = 200;
  }
  write_png(sheet_path, S);
}

}  // namespace mssfem::experiments
