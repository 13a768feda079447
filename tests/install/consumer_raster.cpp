#include <raster/execute.h>
#include <cstdio>
int main() {
  lfm::raster::DrawList l; l.width = l.height = 8; l.viewport = {0, 0, 8, 8};
  l.positions = {{-1, -1, 0, 1}, {1, -1, 0, 1}, {0, 1, 0, 1}}; l.triangles = {{0, 1, 2}};
  lfm::raster::Texture t; t.width = t.height = 1; t.texels = {255, 0, 0}; l.textures.push_back(t);
  lfm::raster::Pass p; p.triangles = {0}; p.texture0 = 0; p.texcoord0.resize(3); l.passes.push_back(p);
  auto fb = lfm::raster::execute(l, lfm::raster::profile_exact());
  int n = 0; for (auto w : fb.writes) n += w; std::printf("%d\n", n); return n > 0 ? 0 : 1;
}
