// A front end that fits by itself: tools/check_front_ends.cmake must refuse it.
void Run() { auto r = magcal::Calibrate(data, options); }
