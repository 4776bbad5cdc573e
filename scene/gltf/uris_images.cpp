// URIs, images (magic bytes and a light header check), samplers and textures.
#include "scene/gltf/validator.h"

namespace obscura::gltf_validation {

namespace {

// Images: recognise the container from its magic bytes, then check the header lightly.

enum class ImageFormat { Unknown, Png, Jpeg, Webp, Ktx2 };

const char* image_mime(ImageFormat f) {
    switch (f) {
        case ImageFormat::Png: return "image/png";
        case ImageFormat::Jpeg: return "image/jpeg";
        case ImageFormat::Webp: return "image/webp";
        case ImageFormat::Ktx2: return "image/ktx2";
        default: return "";
    }
}

ImageFormat detect_image(const std::vector<uint8_t>& b) {
    static const uint8_t png[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
    static const uint8_t ktx2[12] = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, 0x0D, 0x0A, 0x1A, 0x0A};
    if (b.size() >= 8 && std::memcmp(b.data(), png, 8) == 0) return ImageFormat::Png;
    if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return ImageFormat::Jpeg;
    if (b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 && std::memcmp(b.data() + 8, "WEBP", 4) == 0)
        return ImageFormat::Webp;
    if (b.size() >= 12 && std::memcmp(b.data(), ktx2, 12) == 0) return ImageFormat::Ktx2;
    return ImageFormat::Unknown;
}

struct ImageProblem {
    std::string code, message;
};

// PNG: the signature must be followed by a complete IHDR chunk with non-zero dimensions.
std::optional<ImageProblem> check_png(const std::vector<uint8_t>& b, bool complete) {
    if (b.size() < 8 + 8 + 13) {
        if (!complete) return std::nullopt;
        return ImageProblem{"IMAGE_UNEXPECTED_EOS", "Unexpected end of image stream."};
    }
    if (read_u32le(b.data() + 8) != 0x0D000000u || std::memcmp(b.data() + 12, "IHDR", 4) != 0)
        return ImageProblem{"IMAGE_DATA_INVALID", "Image data is invalid. Missing or malformed IHDR chunk."};
    const uint8_t* d = b.data() + 16;
    const uint32_t w = uint32_t(d[0]) << 24 | uint32_t(d[1]) << 16 | uint32_t(d[2]) << 8 | d[3];
    const uint32_t h = uint32_t(d[4]) << 24 | uint32_t(d[5]) << 16 | uint32_t(d[6]) << 8 | d[7];
    if (w == 0 || h == 0) return ImageProblem{"IMAGE_DATA_INVALID", "Image data is invalid. Zero image dimensions."};
    return std::nullopt;
}

// JPEG: walk the marker segments up to the first start-of-frame, checking segment lengths.
std::optional<ImageProblem> check_jpeg(const std::vector<uint8_t>& b, bool complete) {
    size_t i = 2;  // after SOI
    const ImageProblem eos{"IMAGE_UNEXPECTED_EOS", "Unexpected end of image stream."};
    while (true) {
        if (i >= b.size()) return complete ? std::optional(eos) : std::nullopt;
        if (b[i] != 0xFF) return ImageProblem{"IMAGE_DATA_INVALID", "Image data is invalid. Invalid JPEG marker."};
        while (i < b.size() && b[i] == 0xFF) ++i;  // fill bytes
        if (i >= b.size()) return complete ? std::optional(eos) : std::nullopt;
        const uint8_t marker = b[i++];
        if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;  // standalone markers
        if (marker == 0xD9) return ImageProblem{"IMAGE_DATA_INVALID", "Image data is invalid. End of image before frame header."};
        if (i + 2 > b.size()) return complete ? std::optional(eos) : std::nullopt;
        const size_t length = size_t(b[i]) << 8 | b[i + 1];
        if (length < 2) return ImageProblem{"IMAGE_DATA_INVALID", "Image data is invalid. Invalid JPEG marker segment length."};
        const bool start_of_frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
        if (start_of_frame) {
            if (length < 8) return ImageProblem{"IMAGE_DATA_INVALID", "Image data is invalid. Invalid JPEG frame header."};
            if (i + 7 > b.size()) return complete ? std::optional(eos) : std::nullopt;
            return std::nullopt;
        }
        i += length;
    }
}

}  // namespace

// Classifies a URI (RFC 3986): data:, a relative reference to resolve against the file's folder,
// an absolute URI of another scheme (not fetched), or malformed.
UriKind classify_uri(std::string_view uri, std::string& why) {
    const size_t stop = uri.find_first_of(":/?#");
    if (stop != std::string_view::npos && uri[stop] == ':') {
        if (stop == 0) { why = "Invalid empty scheme"; return UriKind::Invalid; }
        const std::string_view scheme = uri.substr(0, stop);
        bool valid = std::isalpha((unsigned char)scheme[0]) != 0;
        for (char c : scheme)
            if (!(std::isalnum((unsigned char)c) || c == '+' || c == '-' || c == '.')) valid = false;
        if (!valid) { why = "Illegal scheme character"; return UriKind::Invalid; }
        std::string lower(scheme);
        for (char& c : lower) c = char(std::tolower((unsigned char)c));
        return lower == "data" ? UriKind::Data : UriKind::NonRelative;
    }
    std::string decoded;
    if (!percent_decode(uri, decoded)) { why = "Invalid URL encoding"; return UriKind::Invalid; }
    return UriKind::Relative;
}

void Validator::check_images() {
    image_count_ = root_count("images");
    for_each_root_object("images", [&](const json& o, const std::string& p, size_t) {
        check_common(o, p, Loc::Image);
        const std::string* uri = get_string(o, p, "uri", false);
        const int64_t view = get_index(o, p, "bufferView", false);
        const std::string* mime = get_string(o, p, "mimeType", false);
        const bool has_uri = member(o, "uri") != nullptr, has_view = member(o, "bufferView") != nullptr;
        if (has_uri == has_view) error("ONE_OF_MISMATCH", p, "Exactly one of ('bufferView', 'uri') properties must be defined.");
        if (has_view && !member(o, "mimeType"))
            error("UNSATISFIED_DEPENDENCY", ptr(p, "bufferView"), "Dependency failed. 'mimeType' must be defined.");
        if (mime) check_enabled_image_mime(*mime, p);

        std::vector<uint8_t> bytes;
        bool have_bytes = false, complete = true;
        std::string data_uri_mime;
        if (uri && !has_view) have_bytes = load_image_uri(*uri, ptr(p, "uri"), bytes, complete, data_uri_mime);
        if (has_view && resolve(view, views_.size(), ptr(p, "bufferView"))) {
            const BufferViewInfo& v = views_[size_t(view)];
            if (v.byte_stride > 0)
                error("IMAGE_BUFFER_VIEW_WITH_BYTESTRIDE", ptr(p, "bufferView"), "bufferView.byteStride must not be defined for buffer views containing image data.");
            if (v.ok && buffers_[size_t(v.buffer)].has_data) {
                const std::vector<uint8_t>& data = buffers_[size_t(v.buffer)].data;
                if (__int128(v.byte_offset) + v.byte_length <= __int128(data.size())) {
                    bytes.assign(data.begin() + v.byte_offset, data.begin() + v.byte_offset + v.byte_length);
                    have_bytes = true;
                }
            }
        }
        if (have_bytes) check_image_bytes(bytes, complete, mime, data_uri_mime, uri && !has_view ? ptr(p, "uri") : p, p);
    });
}

// WebP and KTX2 images are only allowed with the extension that introduces them.
void Validator::check_enabled_image_mime(const std::string& mime, const std::string& p) {
    if ((mime == "image/webp" && !extensions_used_.count("EXT_texture_webp")) ||
        (mime == "image/ktx2" && !extensions_used_.count("KHR_texture_basisu")))
        error("IMAGE_NON_ENABLED_MIME_TYPE", p, "'" + mime + "' MIME type requires an extension.");
}

bool Validator::load_image_uri(const std::string& uri, const std::string& up, std::vector<uint8_t>& bytes, bool& complete, std::string& data_mime) {
    std::string why;
    switch (classify_uri(uri, why)) {
        case UriKind::Invalid:
            error("INVALID_URI", up, "Invalid URI '" + uri.substr(0, 64) + "'. Parser output: " + why);
            return false;
        case UriKind::NonRelative:
            return false;
        case UriKind::Data: {
            auto data = parse_data_uri(uri, why);
            if (!data) {
                error("INVALID_URI", up, "Invalid URI '" + uri.substr(0, 64) + "'. Parser output: " + why);
                return false;
            }
            data_mime = data->media_type;
            bytes = std::move(data->bytes);
            return true;
        }
        case UriKind::Relative: {
            std::string decoded;
            percent_decode(uri, decoded);
            const FileRead read = read_scene_resource(path_, decoded, kImagePrefixBytes, kMaxImageFileBytes, bytes);
            if (!read.ok) {
                report_unread_resource(up, uri, read, kMaxImageFileBytes, "256 MiB an image file");
                return false;
            }
            complete = read.file_size == bytes.size();
            return true;
        }
    }
    return false;
}

void Validator::check_image_bytes(const std::vector<uint8_t>& bytes, bool complete, const std::string* mime, const std::string& data_mime,
                                  const std::string& data_ptr, const std::string& p) {
    const ImageFormat format = detect_image(bytes);
    if (format == ImageFormat::Unknown) return;  // unrecognised formats are only a warning
    const std::string detected = image_mime(format);
    if (!data_mime.empty() && data_mime != detected) {
        error("INVALID_URI", data_ptr, "Invalid URI. Parser output: The declared mediatype does not match the embedded content.");
        return;
    }
    if (mime && *mime != detected) {
        error("IMAGE_MIME_TYPE_INVALID", data_ptr, "Recognized image format '" + detected + "' does not match declared image format '" + *mime + "'.");
        return;
    }
    if (!mime) check_enabled_image_mime(detected, p);
    std::optional<ImageProblem> problem;
    if (format == ImageFormat::Png) problem = check_png(bytes, complete);
    if (format == ImageFormat::Jpeg) problem = check_jpeg(bytes, complete);
    if (problem) error(problem->code, p, problem->message);
}

void Validator::check_samplers() {
    sampler_count_ = root_count("samplers");
    for_each_root_object("samplers", [&](const json& o, const std::string& p, size_t) {
        check_common(o, p, Loc::Sampler);
        for (const char* key : {"magFilter", "minFilter", "wrapS", "wrapT"}) get_uint(o, p, key, false);
    });
}

void Validator::check_textures() {
    texture_count_ = root_count("textures");
    for_each_root_object("textures", [&](const json& o, const std::string& p, size_t) {
        check_common(o, p, Loc::Texture);
        resolve(get_index(o, p, "sampler", false), sampler_count_, ptr(p, "sampler"));
        resolve(get_index(o, p, "source", false), image_count_, ptr(p, "source"));
        for (const char* name : {"EXT_texture_webp", "KHR_texture_basisu"}) {
            if (const json* e = extension(o, name)) {
                const std::string ep = extension_ptr(p, name);
                check_common(*e, ep, Loc::Other);
                resolve(get_index(*e, ep, "source", false), image_count_, ptr(ep, "source"));
            }
        }
    });
}

}  // namespace obscura::gltf_validation
