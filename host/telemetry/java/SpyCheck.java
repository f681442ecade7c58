// SpyCheck: does lcm-spy decode our channels? Builds lcm-spy's own type
// database (lcm.spy.LCMTypeDatabase, which scans the classpath the way
// lcm-spy does when it starts) and looks up the fingerprint of every type
// named on the command line. Headless: no window is opened.
//
//   java -cp LCM_JAR:TYPES_JAR host/telemetry/java/SpyCheck.java jaco2.arm_status_t ...
//
// Prints one line per type and "N passed, N failed"; exits 1 if any is not
// found (or none was named).
public class SpyCheck {
    public static void main(String[] args) throws Exception {
        lcm.spy.LCMTypeDatabase db = new lcm.spy.LCMTypeDatabase();
        int missing = 0;
        for (String name : args) {
            Class<?> c = Class.forName(name);
            long fp = c.getField("LCM_FINGERPRINT").getLong(null);
            Class<?> found = db.getClassByFingerprint(fp);
            boolean ok = found != null && found.getName().equals(name);
            if (!ok) missing++;
            System.out.printf("%s %s (fingerprint 0x%016x)%n", ok ? "decodes" : "MISSING", name, fp);
        }
        System.out.printf("%d passed, %d failed%n", args.length - missing, missing);
        System.exit(missing == 0 && args.length > 0 ? 0 : 1);
    }
}
