#include "core/image_io.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <cstring>

#include "core/error.h"
#include "core/file_io.h"

namespace obscura {
namespace {
// The image is encoded into memory and the bytes written by write_file_bytes, which checks every
// write: OpenImageIO's PNG and EXR writers do not always report a failed write (into a full file
// system a small PNG or EXR came out truncated with no error, and was renamed into place).
void write_with_oiio(const std::string& temp, const std::string& format_name, const OIIO::ImageSpec& spec,
                     const std::vector<const void*>& planes, const std::vector<OIIO::TypeDesc>& types) {
    auto out = OIIO::ImageOutput::create(format_name);
    if (!out) throw Error("no " + format_name + " writer: " + OIIO::geterror());
    if (!out->supports("ioproxy")) throw Error("the " + format_name + " writer cannot encode into memory");
    std::vector<unsigned char> encoded;
    OIIO::Filesystem::IOVecOutput memory(encoded);
    if (!out->set_ioproxy(&memory)) throw Error(out->geterror());
    if (!out->open(temp, spec)) throw Error(out->geterror());
    bool ok = true;
    if (planes.size() == 1) {
        ok = out->write_image(types[0], planes[0]);
    } else {
        // Interleave one scanline at a time; the per-channel types are kept exactly.
        size_t pixel_bytes = 0;
        for (auto t : types) pixel_bytes += t.size();
        std::vector<unsigned char> line(size_t(spec.width) * pixel_bytes);
        for (int y = 0; y < spec.height && ok; ++y) {
            for (int x = 0; x < spec.width; ++x) {
                unsigned char* dst = line.data() + size_t(x) * pixel_bytes;
                for (size_t c = 0; c < planes.size(); ++c) {
                    size_t sz = types[c].size();
                    std::memcpy(dst, static_cast<const unsigned char*>(planes[c]) + (size_t(y) * spec.width + x) * sz, sz);
                    dst += sz;
                }
            }
            ok = out->write_scanline(y, 0, OIIO::TypeUnknown, line.data());
        }
    }
    if (!ok) {
        std::string err = out->geterror();
        out->close();
        throw Error(err);
    }
    if (!out->close()) throw Error(out->geterror());
    write_file_bytes(temp, encoded.data(), encoded.size());
}
}  // namespace

void write_exr(const std::string& path, int width, int height, const std::vector<ExrChannel>& channels,
               const std::map<std::string, std::string>& attributes) {
    OIIO::ImageSpec spec(width, height, int(channels.size()), OIIO::TypeDesc::FLOAT);
    spec.channelnames.clear();
    std::vector<const void*> planes;
    std::vector<OIIO::TypeDesc> types;
    for (const auto& c : channels) {
        spec.channelnames.push_back(c.name);
        OIIO::TypeDesc t = c.type == ExrType::Float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT;
        spec.channelformats.push_back(t);
        types.push_back(t);
        planes.push_back(c.data);
    }
    spec.attribute("compression", "zip");
    for (const auto& [k, v] : attributes) spec.attribute(k, v);
    write_atomically(path, [&](const std::string& temp) { write_with_oiio(temp, "openexr", spec, planes, types); });
}

void write_png(const std::string& path, int width, int height, int channels, const std::vector<uint8_t>& pixels) {
    OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT8);
    write_atomically(path, [&](const std::string& temp) {
        write_with_oiio(temp, "png", spec, {pixels.data()}, {OIIO::TypeDesc::UINT8});
    });
}

ExrImage read_exr(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw Error(path + ": cannot read: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    ExrImage img;
    img.width = spec.width;
    img.height = spec.height;
    std::vector<float> all(size_t(spec.width) * spec.height * spec.nchannels);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data()))
        throw Error(path + ": cannot read: " + in->geterror());
    for (int c = 0; c < spec.nchannels; ++c) {
        auto& dst = img.channels[spec.channelnames[c]];
        dst.resize(size_t(spec.width) * spec.height);
        for (size_t i = 0; i < dst.size(); ++i) dst[i] = all[i * spec.nchannels + c];
    }
    return img;
}
}  // namespace obscura
