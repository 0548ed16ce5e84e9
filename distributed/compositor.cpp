// The exact (direct send) and sepia (pipeline) compositing schedules; see compositor.h.
#include "distributed/compositor.h"

#include <algorithm>
#include <cstdint>
#include <stdexcept>

#include "engine/over_blend.h"

namespace vf::dist {
namespace {

// A part of a layer inside one strip, received or local.
struct Part {
  int order = 0;
  ScreenRect rect;
  std::vector<glm::vec4> pixels;
};

ScreenRect clipRows(const ScreenRect& r, int y0, int y1) {
  return {r.x0, std::max(r.y0, y0), r.x1, std::min(r.y1, y1)};
}

const glm::vec4* layerRow(const Layer& layer, int y) {
  return layer.pixels + static_cast<std::size_t>(y - layer.rect.y0) * layer.rect.width();
}

std::vector<const Layer*> sortedLayers(const CompositeFrame& frame) {
  std::vector<const Layer*> out;
  for (const Layer& l : frame.layers) {
    if (!l.rect.empty()) out.push_back(&l);
  }
  std::sort(out.begin(), out.end(),
            [](const Layer* a, const Layer* b) { return a->order < b->order; });
  return out;
}

void checkFrame(const Communicator& comm, const CompositeFrame& frame) {
  for (const Layer& l : frame.layers) {
    if (l.rect.empty()) continue;
    if (l.rect.x0 < 0 || l.rect.y0 < 0 || l.rect.x1 > frame.widthPx || l.rect.y1 > frame.heightPx) {
      throw std::logic_error("composite: a layer reaches outside the frame");
    }
  }
  if (!frame.rankOrder.empty() && static_cast<int>(frame.rankOrder.size()) != comm.size()) {
    throw std::logic_error("composite: the rank order must name every rank once");
  }
}

// Folds the rows [y0, y1) of the layers (front to back) onto a strip buffer of full width.
void foldLayersOntoStrip(const std::vector<const Layer*>& layers, int widthPx, int y0, int y1,
                         std::vector<glm::vec4>& strip) {
  for (const Layer* l : layers) {
    const ScreenRect r = clipRows(l->rect, y0, y1);
    for (int y = r.y0; y < r.y1; ++y) {
      glm::vec4* acc = strip.data() + static_cast<std::size_t>(y - y0) * widthPx + r.x0;
      blendRowUnder(&acc->x, &layerRow(*l, y)->x, r.width());
    }
  }
}

void placeStrip(Image& frame, int y0, int y1, const glm::vec4* rows) {
  std::copy_n(rows, static_cast<std::size_t>(y1 - y0) * frame.width, &frame.at(0, y0));
}

class ExactCompositor final : public Compositor {
 public:
  Image composite(Communicator& comm, const CompositeFrame& frame) const override {
    checkFrame(comm, frame);
    const int ranks = comm.size();
    const int me = comm.rank();
    const StripLayout strips(frame.heightPx, ranks);
    const std::vector<const Layer*> layers = sortedLayers(frame);

    // One message per owner: the parts of this rank's layers in the owner's strips, each
    // (order, rect, pixels), ended by order -1.
    std::vector<ByteWriter> toOwner(static_cast<std::size_t>(ranks));
    for (const Layer* l : layers) {
      const int first = l->rect.y0 / strips.rowsPerStrip;
      const int last = (l->rect.y1 - 1) / strips.rowsPerStrip;
      for (int s = first; s <= last; ++s) {
        const ScreenRect r = clipRows(l->rect, strips.y0(s), strips.y1(s));
        ByteWriter& w = toOwner[static_cast<std::size_t>(s % ranks)];
        w.put<std::int32_t>(l->order);
        w.put<ScreenRect>(r);
        for (int y = r.y0; y < r.y1; ++y) {
          w.putArray(layerRow(*l, y), static_cast<std::size_t>(r.width()));
        }
      }
    }
    for (ByteWriter& w : toOwner) w.put<std::int32_t>(-1);
    for (int o = 0; o < ranks; ++o) {
      if (o != me) comm.send(o, kTagParts, toOwner[static_cast<std::size_t>(o)].take());
    }

    // The parts of every rank for this rank's strips, by strip.
    std::vector<std::vector<Part>> byStrip(static_cast<std::size_t>(strips.count));
    auto unpack = [&](const Bytes& message) {
      ByteReader reader(message);
      for (;;) {
        const std::int32_t order = reader.get<std::int32_t>();
        if (order < 0) break;
        Part p;
        p.order = order;
        p.rect = reader.get<ScreenRect>();
        p.pixels.resize(static_cast<std::size_t>(p.rect.width()) * p.rect.height());
        for (int y = 0; y < p.rect.height(); ++y) {
          const std::vector<glm::vec4> row = reader.getArray<glm::vec4>();
          std::copy(row.begin(), row.end(),
                    p.pixels.begin() + static_cast<std::ptrdiff_t>(y) * p.rect.width());
        }
        const int s = p.rect.y0 / strips.rowsPerStrip;
        byStrip[static_cast<std::size_t>(s)].push_back(std::move(p));
      }
    };
    unpack(toOwner[static_cast<std::size_t>(me)].take());
    for (int r = 0; r < ranks; ++r) {
      if (r != me) unpack(comm.receive(r, kTagParts));
    }

    // Fold each owned strip front to back; the owned strips travel to rank 0 in one message.
    Image result = me == 0 ? Image(frame.widthPx, frame.heightPx) : Image();
    ByteWriter toRoot;
    std::vector<glm::vec4> strip;
    for (int s = me; s < strips.count; s += ranks) {
      std::vector<Part>& parts = byStrip[static_cast<std::size_t>(s)];
      std::sort(parts.begin(), parts.end(),
                [](const Part& a, const Part& b) { return a.order < b.order; });
      const int y0 = strips.y0(s), y1 = strips.y1(s);
      strip.assign(static_cast<std::size_t>(y1 - y0) * frame.widthPx, glm::vec4(0.0f));
      for (const Part& p : parts) {
        for (int y = p.rect.y0; y < p.rect.y1; ++y) {
          glm::vec4* acc =
              strip.data() + static_cast<std::size_t>(y - y0) * frame.widthPx + p.rect.x0;
          const glm::vec4* src =
              p.pixels.data() + static_cast<std::size_t>(y - p.rect.y0) * p.rect.width();
          blendRowUnder(&acc->x, &src->x, p.rect.width());
        }
      }
      if (me == 0) {
        placeStrip(result, y0, y1, strip.data());
      } else {
        toRoot.putArray(strip.data(), strip.size());
      }
    }
    if (me != 0) {
      comm.send(0, kTagStrips, toRoot.take());
    } else {
      for (int r = 1; r < ranks; ++r) {
        const Bytes message = comm.receive(r, kTagStrips);
        ByteReader reader(message);
        for (int s = r; s < strips.count; s += ranks) {
          const std::vector<glm::vec4> rows = reader.getArray<glm::vec4>();
          placeStrip(result, strips.y0(s), strips.y1(s), rows.data());
        }
      }
    }
    comm.flush();
    return result;
  }
};

class SepiaCompositor final : public Compositor {
 public:
  Image composite(Communicator& comm, const CompositeFrame& frame) const override {
    checkFrame(comm, frame);
    const int ranks = comm.size();
    const int me = comm.rank();
    std::vector<int> order = frame.rankOrder;
    if (order.empty()) {
      for (int r = 0; r < ranks; ++r) order.push_back(r);
    }
    const auto at = std::find(order.begin(), order.end(), me);
    if (at == order.end()) throw std::logic_error("composite: this rank is not in the rank order");
    const std::size_t position = static_cast<std::size_t>(at - order.begin());
    const bool first = position == 0;
    const bool last = position + 1 == order.size();
    const StripLayout strips(frame.heightPx, ranks);
    const std::vector<const Layer*> layers = sortedLayers(frame);

    Image result = me == 0 ? Image(frame.widthPx, frame.heightPx) : Image();
    std::vector<glm::vec4> strip;
    for (int s = 0; s < strips.count; ++s) {
      const int y0 = strips.y0(s), y1 = strips.y1(s);
      const std::size_t pixels = static_cast<std::size_t>(y1 - y0) * frame.widthPx;
      if (first) {
        strip.assign(pixels, glm::vec4(0.0f));
      } else {
        const Bytes message = comm.receive(order[position - 1], kTagPipeline);
        ByteReader reader(message);
        strip = reader.getArray<glm::vec4>();
        if (strip.size() != pixels) throw std::logic_error("composite: a strip of the wrong size");
      }
      foldLayersOntoStrip(layers, frame.widthPx, y0, y1, strip);
      if (!last) {
        ByteWriter w;
        w.putArray(strip.data(), strip.size());
        comm.send(order[position + 1], kTagPipeline, w.take());
      } else if (me != 0) {
        ByteWriter w;
        w.putArray(strip.data(), strip.size());
        comm.send(0, kTagStrips, w.take());
      } else {
        placeStrip(result, y0, y1, strip.data());
      }
    }
    if (me == 0 && !last) {
      for (int s = 0; s < strips.count; ++s) {
        const Bytes message = comm.receive(order.back(), kTagStrips);
        ByteReader reader(message);
        const std::vector<glm::vec4> rows = reader.getArray<glm::vec4>();
        placeStrip(result, strips.y0(s), strips.y1(s), rows.data());
      }
    }
    comm.flush();
    return result;
  }
};

}  // namespace

StripLayout::StripLayout(int height, int ranks) : heightPx(height) {
  // About two strips per rank (each owner gets a spread of the frame; the pipeline has strips
  // to overlap), at most 32 rows each so that a strip of a 4K frame stays in cache.
  const int wanted = std::max(1, 2 * ranks);
  rowsPerStrip = std::clamp((height + wanted - 1) / wanted, 1, 32);
  count = height <= 0 ? 0 : (height + rowsPerStrip - 1) / rowsPerStrip;
}

std::unique_ptr<Compositor> makeCompositor(CompositeSchedule schedule) {
  switch (schedule) {
    case CompositeSchedule::Exact:
      return std::make_unique<ExactCompositor>();
    case CompositeSchedule::Sepia:
      return std::make_unique<SepiaCompositor>();
  }
  throw std::logic_error("unknown compositing schedule");
}

}  // namespace vf::dist
