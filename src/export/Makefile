# Builds the example program. The flags keep the arithmetic as spotdog's (no fused
# multiply-adds, no fast-math), which the bit-exact check relies on.
CC ?= cc
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -Werror -ffp-contract=off
LDLIBS = -lm

all: spotdog_example

spotdog_example: example_main.c spotdog.c spotdog.h spotdog_params.h
	$(CC) $(CFLAGS) $(CPPFLAGS) -o $@ example_main.c spotdog.c $(LDLIBS)

spotdog_example_float: example_main.c spotdog.c spotdog.h spotdog_params.h
	$(CC) $(CFLAGS) $(CPPFLAGS) -DSPOTDOG_FLOAT -o $@ example_main.c spotdog.c $(LDLIBS)

clean:
	rm -f spotdog_example spotdog_example_float

.PHONY: all clean
