// Decodes every event of an LCM log with the project's Java message classes (build/hrl_types.jar),
// as lcm-spy does, and fails on any event it cannot decode: an unknown fingerprint, a payload that
// does not decode, one that does not re-encode to the same bytes, or a type on the wrong channel.
// Usage: java -cp /usr/share/java/lcm.jar:build/hrl_types.jar:DIR DecodeLog [-q] LOG [TYPES_JAR]

import java.io.ByteArrayOutputStream;
import java.io.DataOutputStream;
import java.io.File;
import java.io.IOException;
import java.lang.reflect.Constructor;
import java.lang.reflect.Method;
import java.util.Enumeration;
import java.util.Map;
import java.util.TreeMap;
import java.util.jar.JarEntry;
import java.util.jar.JarFile;

import lcm.logging.Log;

public class DecodeLog {
    static final class Type {
        final String name;
        final Constructor<?> fromBytes;
        final Method encode;
        Type(Class<?> c) throws ReflectiveOperationException {
            name = c.getSimpleName();
            fromBytes = c.getConstructor(byte[].class);
            encode = c.getMethod("encode", java.io.DataOutput.class);
        }
    }

    public static void main(String[] args) throws Exception {
        boolean quiet = false;
        int a = 0;
        if (a < args.length && args[a].equals("-q")) { quiet = true; a++; }
        if (args.length - a < 1 || args.length - a > 2 || args[a].equals("-h")) {
            System.err.println("Usage: DecodeLog [-q] LOG [TYPES_JAR]  (default TYPES_JAR: build/hrl_types.jar)");
            System.exit(args.length - a == 1 && args[a].equals("-h") ? 0 : 1);
        }
        String logPath = args[a];
        String jarPath = args.length - a == 2 ? args[a + 1] : "build/hrl_types.jar";

        // every class of package hrl in the jar, by its fingerprint
        Map<Long, Type> types = new TreeMap<>();
        try (JarFile jar = new JarFile(jarPath)) {
            for (Enumeration<JarEntry> e = jar.entries(); e.hasMoreElements();) {
                String n = e.nextElement().getName();
                if (!n.startsWith("hrl/") || !n.endsWith(".class") || n.contains("$")) continue;
                Class<?> c = Class.forName(n.substring(0, n.length() - 6).replace('/', '.'));
                long fp = c.getField("LCM_FINGERPRINT").getLong(null);
                types.put(fp, new Type(c));
            }
        } catch (IOException e) {
            System.err.println("DecodeLog: cannot read " + jarPath + ": " + e.getMessage());
            System.exit(1);
        }
        if (types.isEmpty()) {
            System.err.println("DecodeLog: no hrl message classes in " + jarPath);
            System.exit(1);
        }

        Log log;
        try {
            log = new Log(logPath, "r");
        } catch (IOException e) {
            System.err.println("DecodeLog: cannot read " + logPath + ": " + e.getMessage());
            System.exit(1);
            return;
        }
        Map<String, long[]> perChannel = new TreeMap<>();
        Map<String, String> channelType = new TreeMap<>();
        long events = 0, bad = 0;
        while (true) {
            Log.Event ev;
            try {
                ev = log.readNext();
            } catch (java.io.EOFException e) {
                break;
            }
            events++;
            if (ev.channel.equals("LCM_SELF_TEST")) continue; // LCM's own start-up probe
            String why = null;
            Type t = null;
            if (ev.data.length < 8) {
                why = "payload of " + ev.data.length + " bytes";
            } else {
                long fp = 0;
                for (int i = 0; i < 8; i++) fp = (fp << 8) | (ev.data[i] & 0xff);
                t = types.get(fp);
                if (t == null) why = String.format("unknown fingerprint %016x", fp);
            }
            if (t != null) {
                try {
                    Object msg = t.fromBytes.newInstance((Object) ev.data);
                    ByteArrayOutputStream bo = new ByteArrayOutputStream();
                    t.encode.invoke(msg, new DataOutputStream(bo));
                    if (!java.util.Arrays.equals(bo.toByteArray(), ev.data))
                        why = t.name + " does not re-encode to the same bytes";
                } catch (ReflectiveOperationException e) {
                    Throwable c = e.getCause() != null ? e.getCause() : e;
                    why = t.name + ": " + c;
                }
                // the stack's channels carry one type each: CHANNEL -> channel_t
                String expect = ev.channel.toLowerCase() + "_t";
                boolean known = false;
                for (Type k : types.values()) known |= k.name.equals(expect);
                if (why == null && known && !t.name.equals(expect))
                    why = "channel " + ev.channel + " carries " + t.name;
                String prev = channelType.putIfAbsent(ev.channel, t.name);
                if (why == null && prev != null && !prev.equals(t.name))
                    why = "channel " + ev.channel + " carries both " + prev + " and " + t.name;
            }
            long[] n = perChannel.computeIfAbsent(ev.channel, k -> new long[2]);
            n[0]++;
            if (why != null) {
                n[1]++;
                if (bad++ < 10) System.err.println("DecodeLog: event " + (events - 1) + " on " + ev.channel + ": " + why);
            }
        }
        log.close();
        if (!quiet) {
            for (Map.Entry<String, long[]> e : perChannel.entrySet())
                System.out.printf("%-16s %-18s %8d events %6d undecodable%n", e.getKey(),
                        channelType.getOrDefault(e.getKey(), "?"), e.getValue()[0], e.getValue()[1]);
        }
        System.out.printf("DecodeLog: %d events on %d channels, %d types, %d undecodable%n", events,
                perChannel.size(), new java.util.TreeSet<>(channelType.values()).size(), bad);
        System.exit(bad == 0 && events > 0 ? 0 : 1);
    }
}
