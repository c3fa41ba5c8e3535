/* The C interface between the engine and libvantage_oiio.so, the module that holds every use of
 * OpenImageIO. The module is opened with dlopen only when an image needs it (WebP or EXR output,
 * a texture that is neither PNG nor JPEG, an environment map), so that a process that never
 * does pays nothing for OpenImageIO's ~250 shared libraries. Plain C types only: no exception,
 * allocation or C++ object crosses it. Every function returns 1 on success, or 0 with a
 * NUL-terminated message (cut to errorSize) in error. */
#pragma once

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { VANTAGE_OIIO_ABI_VERSION = 1 };

typedef struct VantageOiioApi {
    int abiVersion; /* VANTAGE_OIIO_ABI_VERSION */
    /* The header of an in-memory image whose format the extension names (".webp"). */
    int (*readHeader)(const uint8_t* bytes, size_t size, const char* extension, int* width, int* height,
                      int* channels, char* error, size_t errorSize);
    /* Its first `channels` channels at 8 bits, straight alpha, into out (width × height × channels). */
    int (*decode8)(const uint8_t* bytes, size_t size, const char* extension, int channels, uint8_t* out,
                   char* error, size_t errorSize);
    /* A file's header, then its first `channels` channels as float into out (width × height × channels). */
    int (*readFileHeader)(const char* path, int* width, int* height, int* channels, char* error, size_t errorSize);
    int (*readFileFloat)(const char* path, int channels, float* out, char* error, size_t errorSize);
    /* An in-memory file of the format the extension names: pixels are uint8 (isFloat 0) or float
     * (stored as half in EXR), width × height × channels; compression is OpenImageIO's attribute
     * value or empty. The encoded bytes are handed to append(sink, …) once. */
    int (*encode)(const void* pixels, int isFloat, int width, int height, int channels, const char* extension,
                  const char* compression, void* sink, void (*append)(void* sink, const uint8_t* data, size_t size),
                  char* error, size_t errorSize);
} VantageOiioApi;

/* The module's one exported symbol. */
#define VANTAGE_OIIO_ENTRY "vantage_oiio_api"
typedef const VantageOiioApi* (*VantageOiioEntry)(void);

#ifdef __cplusplus
}
#endif
