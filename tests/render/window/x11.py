# What xdotool cannot do, for the window test (python3-xlib):
#   x11.py delete WINDOW       send WM_DELETE_WINDOW, as a window manager's close button does
#   x11.py shot WINDOW FILE    write the window's pixels, as the X server holds them, as PPM
import sys

from Xlib import X, display, protocol

command, window_id = sys.argv[1], int(sys.argv[2], 0)
d = display.Display()
window = d.create_resource_object("window", window_id)
if command == "delete":
    protocols = d.intern_atom("WM_PROTOCOLS")
    delete = d.intern_atom("WM_DELETE_WINDOW")
    event = protocol.event.ClientMessage(
        window=window, client_type=protocols, data=(32, [delete, X.CurrentTime, 0, 0, 0])
    )
    window.send_event(event, event_mask=X.NoEventMask)
    d.flush()
elif command == "shot":
    geometry = window.get_geometry()
    width, height = geometry.width, geometry.height
    image = window.get_image(0, 0, width, height, X.ZPixmap, 0xFFFFFFFF)
    data = image.data
    # 24-bit visuals come as 4 bytes per pixel, blue first.
    rgb = bytearray(width * height * 3)
    rgb[0::3] = data[2::4]
    rgb[1::3] = data[1::4]
    rgb[2::3] = data[0::4]
    with open(sys.argv[3], "wb") as out:
        out.write(b"P6\n%d %d\n255\n" % (width, height))
        out.write(rgb)
else:
    sys.exit("unknown command " + command)
