// OpenList's Push and Pop are defined inline in open_list.h, because they are the inner loop of
// every search and a call across translation units would cost more than the sift itself.
#include "rescueplan/core/open_list.h"
