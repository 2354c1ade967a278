# The same program built through pkg-config:
#   make PKG_CONFIG_PATH=/where/canopy/is/lib/pkgconfig          (shared library)
#   make PKG_CONFIG_PATH=... STATIC=1                            (libcanopy.a)
# For the shared build, run with LD_LIBRARY_PATH set to canopy's libdir unless
# canopy is installed where the dynamic loader looks (e.g. /usr/local/lib).
PKG_CONFIG ?= pkg-config
CFLAGS ?= -O2 -Wall -Wextra
CFLAGS += -std=c11
CPPFLAGS += $(shell $(PKG_CONFIG) --cflags canopy)
ifdef STATIC
# -l:libcanopy.a picks the archive even where libcanopy.so also exists.
LDLIBS += $(patsubst -lcanopy,-l:libcanopy.a,$(shell $(PKG_CONFIG) --static --libs canopy))
else
LDLIBS += $(shell $(PKG_CONFIG) --libs canopy)
endif

embed: embed.c
	$(CC) $(CPPFLAGS) $(CFLAGS) $(LDFLAGS) -o $@ embed.c $(LDLIBS)

clean:
	rm -f embed

.PHONY: clean
