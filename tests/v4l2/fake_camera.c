/*
 * A V4L2 capture device in user space, for testing robofish's V4L2 source on a machine with no
 * camera and no kernel module to fake one (vivid, v4l2loopback). Preloaded into robofish
 * (LD_PRELOAD), it takes over one path and answers the ioctls of the kernel's V4L2 API as
 * <linux/videodev2.h> defines them: QUERYCAP, G_FMT/S_FMT/TRY_FMT, REQBUFS, QUERYBUF, QBUF,
 * DQBUF, STREAMON, STREAMOFF, with mmap()ed buffers. Frames are paced at the given rate and
 * stamped on the monotonic clock, as a UVC driver does.
 *
 * Environment:
 *   FAKE_V4L2_PATH     the device path taken over (a real character device, e.g. /dev/full,
 *                      so that robofish sees a device node)
 *   FAKE_V4L2_FORMAT   MJPG (frames from FAKE_V4L2_FRAMES/00001.jpg, 00002.jpg, ...) or YUYV
 *                      (frames back to back in the raw file FAKE_V4L2_FRAMES)
 *   FAKE_V4L2_WIDTH, FAKE_V4L2_HEIGHT, FAKE_V4L2_FPS
 *   FAKE_V4L2_UNPLUGGED  a path: while a file is there the camera is unplugged (DQBUF fails
 *                      with ENODEV, open with ENOENT), as when its cable is pulled
 *   FAKE_V4L2_ERROR_EVERY  every Nth frame comes with V4L2_BUF_FLAG_ERROR (0: never)
 * The frames loop when they run out.
 */
#define _GNU_SOURCE
#include <dirent.h>
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define MAX_BUFFERS 8
#define OFFSET_STEP 0x1000000UL

struct buffer {
    void *ptr;
    size_t length;
    int queued;
    int done;
};

static int fake_fd = -1;
static int streaming;
static unsigned width, height, fps, error_every;
static unsigned pixelformat;
static struct buffer buffers[MAX_BUFFERS];
static unsigned buffer_count;
static unsigned long sequence;
static struct timespec started;
static int queue_order[MAX_BUFFERS];
static unsigned queue_len;
static unsigned frame_files;

static const char *env(const char *name) {
    const char *v = getenv(name);
    return v ? v : "";
}

static int unplugged(void) {
    const char *flag = getenv("FAKE_V4L2_UNPLUGGED");
    struct stat st;
    return flag && *flag && stat(flag, &st) == 0;
}

static int is_fake_path(const char *path) {
    const char *p = getenv("FAKE_V4L2_PATH");
    return p && *p && path && strcmp(path, p) == 0;
}

static size_t frame_bytes(void) {
    return pixelformat == V4L2_PIX_FMT_YUYV ? (size_t)width * height * 2
                                            : (size_t)width * height * 2 + 65536;
}

static unsigned count_frame_files(void) {
    unsigned n = 0;
    char name[4096];
    for (;;) {
        snprintf(name, sizeof name, "%s/%05u.jpg", env("FAKE_V4L2_FRAMES"), n + 1);
        if (access(name, R_OK) != 0) return n;
        n++;
    }
}

static int opened(int fd) {
    fake_fd = fd;
    width = (unsigned)atoi(env("FAKE_V4L2_WIDTH"));
    height = (unsigned)atoi(env("FAKE_V4L2_HEIGHT"));
    fps = (unsigned)atoi(env("FAKE_V4L2_FPS"));
    if (fps == 0) fps = 30;
    error_every = (unsigned)atoi(env("FAKE_V4L2_ERROR_EVERY"));
    pixelformat = strcmp(env("FAKE_V4L2_FORMAT"), "YUYV") == 0 ? V4L2_PIX_FMT_YUYV
                                                               : V4L2_PIX_FMT_MJPEG;
    frame_files = pixelformat == V4L2_PIX_FMT_MJPEG ? count_frame_files() : 0;
    streaming = 0;
    /* An earlier stream's buffers are its own to unmap (munmap passes them through). */
    memset(buffers, 0, sizeof buffers);
    buffer_count = 0;
    queue_len = 0;
    sequence = 0;
    return fd;
}

static int open_fake(void) {
    if (unplugged()) {
        errno = ENOENT;
        return -1;
    }
    int (*real_open)(const char *, int, ...) = dlsym(RTLD_NEXT, "open");
    return opened(real_open("/dev/null", O_RDWR | O_CLOEXEC));
}

int open(const char *path, int flags, ...) {
    if (is_fake_path(path)) return open_fake();
    int (*real)(const char *, int, ...) = dlsym(RTLD_NEXT, "open");
    va_list ap;
    va_start(ap, flags);
    mode_t mode = va_arg(ap, mode_t);
    va_end(ap);
    return real(path, flags, mode);
}

int open64(const char *path, int flags, ...) {
    if (is_fake_path(path)) return open_fake();
    int (*real)(const char *, int, ...) = dlsym(RTLD_NEXT, "open64");
    va_list ap;
    va_start(ap, flags);
    mode_t mode = va_arg(ap, mode_t);
    va_end(ap);
    return real(path, flags, mode);
}

int openat(int dir, const char *path, int flags, ...) {
    if (is_fake_path(path)) return open_fake();
    int (*real)(int, const char *, int, ...) = dlsym(RTLD_NEXT, "openat");
    va_list ap;
    va_start(ap, flags);
    mode_t mode = va_arg(ap, mode_t);
    va_end(ap);
    return real(dir, path, flags, mode);
}

int openat64(int dir, const char *path, int flags, ...) {
    if (is_fake_path(path)) return open_fake();
    int (*real)(int, const char *, int, ...) = dlsym(RTLD_NEXT, "openat64");
    va_list ap;
    va_start(ap, flags);
    mode_t mode = va_arg(ap, mode_t);
    va_end(ap);
    return real(dir, path, flags, mode);
}

static void free_buffers(void) {
    int (*real_munmap)(void *, size_t) = dlsym(RTLD_NEXT, "munmap");
    for (unsigned i = 0; i < MAX_BUFFERS; i++) {
        if (buffers[i].ptr) real_munmap(buffers[i].ptr, buffers[i].length);
        memset(&buffers[i], 0, sizeof buffers[i]);
    }
    buffer_count = 0;
    queue_len = 0;
}

int close(int fd) {
    int (*real)(int) = dlsym(RTLD_NEXT, "close");
    if (fd == fake_fd && fd >= 0) {
        free_buffers();
        fake_fd = -1;
    }
    return real(fd);
}

void *mmap(void *addr, size_t length, int prot, int flags, int fd, off_t offset) {
    void *(*real)(void *, size_t, int, int, int, off_t) = dlsym(RTLD_NEXT, "mmap");
    if (fd != fake_fd || fd < 0) return real(addr, length, prot, flags, fd, offset);
    unsigned i = (unsigned)((unsigned long)offset / OFFSET_STEP);
    if (i >= buffer_count || length > buffers[i].length) {
        errno = EINVAL;
        return MAP_FAILED;
    }
    if (!buffers[i].ptr) {
        buffers[i].ptr = real(NULL, buffers[i].length, PROT_READ | PROT_WRITE,
                              MAP_SHARED | MAP_ANONYMOUS, -1, 0);
        if (buffers[i].ptr == MAP_FAILED) {
            buffers[i].ptr = NULL;
            return MAP_FAILED;
        }
    }
    return buffers[i].ptr;
}

int munmap(void *addr, size_t length) {
    int (*real)(void *, size_t) = dlsym(RTLD_NEXT, "munmap");
    for (unsigned i = 0; i < MAX_BUFFERS; i++) {
        if (buffers[i].ptr == addr && addr) {
            int r = real(addr, buffers[i].length);
            buffers[i].ptr = NULL;
            return r;
        }
    }
    return real(addr, length);
}

static void fill_format(struct v4l2_format *f) {
    memset(&f->fmt.pix, 0, sizeof f->fmt.pix);
    f->fmt.pix.width = width;
    f->fmt.pix.height = height;
    f->fmt.pix.pixelformat = pixelformat;
    f->fmt.pix.field = V4L2_FIELD_NONE;
    f->fmt.pix.bytesperline = pixelformat == V4L2_PIX_FMT_YUYV ? width * 2 : 0;
    f->fmt.pix.sizeimage = (unsigned)frame_bytes();
    f->fmt.pix.colorspace = pixelformat == V4L2_PIX_FMT_YUYV ? V4L2_COLORSPACE_REC709
                                                             : V4L2_COLORSPACE_JPEG;
}

/* The next frame's bytes into `dst`; its length, or 0 when it cannot be read. */
static size_t load_frame(unsigned long n, unsigned char *dst, size_t room) {
    if (pixelformat == V4L2_PIX_FMT_MJPEG) {
        if (frame_files == 0) return 0;
        char name[4096];
        snprintf(name, sizeof name, "%s/%05lu.jpg", env("FAKE_V4L2_FRAMES"),
                 n % frame_files + 1);
        FILE *f = fopen(name, "rb");
        if (!f) return 0;
        size_t got = fread(dst, 1, room, f);
        fclose(f);
        return got;
    }
    size_t size = frame_bytes();
    FILE *f = fopen(env("FAKE_V4L2_FRAMES"), "rb");
    if (!f) return 0;
    fseek(f, 0, SEEK_END);
    long total = ftell(f);
    unsigned long frames = total > 0 ? (unsigned long)total / size : 0;
    size_t got = 0;
    if (frames > 0 && size <= room && fseek(f, (long)((n % frames) * size), SEEK_SET) == 0)
        got = fread(dst, 1, size, f);
    fclose(f);
    return got == size ? got : 0;
}

static void wait_for_frame(unsigned long n) {
    struct timespec due = started;
    unsigned long long ns = (unsigned long long)n * 1000000000ULL / fps;
    due.tv_sec += (time_t)(ns / 1000000000ULL);
    due.tv_nsec += (long)(ns % 1000000000ULL);
    if (due.tv_nsec >= 1000000000L) {
        due.tv_sec++;
        due.tv_nsec -= 1000000000L;
    }
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &due, NULL) == EINTR) {
    }
}

static int fake_ioctl(unsigned long request, void *arg) {
    switch (request) {
    case VIDIOC_QUERYCAP: {
        struct v4l2_capability *c = arg;
        memset(c, 0, sizeof *c);
        strcpy((char *)c->driver, "fakecam");
        strcpy((char *)c->card, "robofish test camera");
        strcpy((char *)c->bus_info, "platform:fakecam");
        c->version = 0x060100;
        c->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
        c->capabilities = c->device_caps | V4L2_CAP_DEVICE_CAPS;
        return 0;
    }
    case VIDIOC_G_FMT:
    case VIDIOC_S_FMT:
    case VIDIOC_TRY_FMT: {
        struct v4l2_format *f = arg;
        if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) {
            errno = EINVAL;
            return -1;
        }
        if (request == VIDIOC_S_FMT && streaming) {
            errno = EBUSY;
            return -1;
        }
        /* The driver's own size and format, whatever was asked: as a camera with one mode. */
        fill_format(f);
        return 0;
    }
    case VIDIOC_REQBUFS: {
        struct v4l2_requestbuffers *r = arg;
        if (r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || r->memory != V4L2_MEMORY_MMAP) {
            errno = EINVAL;
            return -1;
        }
        free_buffers();
        if (r->count == 0) return 0;
        if (r->count < 2) r->count = 2;
        if (r->count > MAX_BUFFERS) r->count = MAX_BUFFERS;
        buffer_count = r->count;
        long page = sysconf(_SC_PAGESIZE);
        for (unsigned i = 0; i < buffer_count; i++)
            buffers[i].length = (frame_bytes() + (size_t)page - 1) / (size_t)page * (size_t)page;
        r->capabilities = V4L2_BUF_CAP_SUPPORTS_MMAP;
        return 0;
    }
    case VIDIOC_QUERYBUF:
    case VIDIOC_QBUF: {
        struct v4l2_buffer *b = arg;
        if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->index >= buffer_count) {
            errno = EINVAL;
            return -1;
        }
        struct buffer *buf = &buffers[b->index];
        if (request == VIDIOC_QBUF) {
            if (buf->queued) {
                errno = EINVAL;
                return -1;
            }
            buf->queued = 1;
            buf->done = 0;
            queue_order[queue_len++] = (int)b->index;
        }
        b->length = (unsigned)buf->length;
        b->m.offset = (unsigned)(b->index * OFFSET_STEP);
        b->memory = V4L2_MEMORY_MMAP;
        b->flags = V4L2_BUF_FLAG_MAPPED | V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC |
                   (buf->queued ? V4L2_BUF_FLAG_QUEUED : 0);
        return 0;
    }
    case VIDIOC_STREAMON:
        if (buffer_count == 0) {
            errno = EINVAL;
            return -1;
        }
        streaming = 1;
        clock_gettime(CLOCK_MONOTONIC, &started);
        return 0;
    case VIDIOC_STREAMOFF:
        streaming = 0;
        for (unsigned i = 0; i < buffer_count; i++) buffers[i].queued = 0;
        queue_len = 0;
        return 0;
    case VIDIOC_DQBUF: {
        struct v4l2_buffer *b = arg;
        if (unplugged()) {
            errno = ENODEV;
            return -1;
        }
        if (!streaming || queue_len == 0) {
            errno = EINVAL;
            return -1;
        }
        int i = queue_order[0];
        memmove(queue_order, queue_order + 1, (queue_len - 1) * sizeof queue_order[0]);
        queue_len--;
        struct buffer *buf = &buffers[i];
        wait_for_frame(sequence);
        if (unplugged()) {
            errno = ENODEV;
            return -1;
        }
        size_t used = buf->ptr ? load_frame(sequence, buf->ptr, buf->length) : 0;
        struct timespec now;
        clock_gettime(CLOCK_MONOTONIC, &now);
        buf->queued = 0;
        memset(b, 0, sizeof *b);
        b->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b->memory = V4L2_MEMORY_MMAP;
        b->index = (unsigned)i;
        b->bytesused = (unsigned)used;
        b->length = (unsigned)buf->length;
        b->m.offset = (unsigned)(i * OFFSET_STEP);
        b->field = V4L2_FIELD_NONE;
        b->sequence = (unsigned)sequence;
        b->timestamp.tv_sec = now.tv_sec;
        b->timestamp.tv_usec = now.tv_nsec / 1000;
        b->flags = V4L2_BUF_FLAG_MAPPED | V4L2_BUF_FLAG_DONE | V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
        if (used == 0 || (error_every && (sequence + 1) % error_every == 0))
            b->flags |= V4L2_BUF_FLAG_ERROR;
        sequence++;
        return 0;
    }
    default:
        errno = ENOTTY;
        return -1;
    }
}

int ioctl(int fd, unsigned long request, ...) {
    va_list ap;
    va_start(ap, request);
    void *arg = va_arg(ap, void *);
    va_end(ap);
    if (fd == fake_fd && fd >= 0) return fake_ioctl(request, arg);
    int (*real)(int, unsigned long, ...) = dlsym(RTLD_NEXT, "ioctl");
    return real(fd, request, arg);
}
